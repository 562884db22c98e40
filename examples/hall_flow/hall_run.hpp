// SPDX-License-Identifier: MIT
#pragma once
// The virtual Hall flow meter run: geometry, particles, phases and measurements.
// All mutable run bookkeeping lives in RunState (phase, counters, flow record, snapshot list), so
// a run can be checkpointed between two calls of HallRun::advance() and resumed from a state.
//   phase settle     plug closed, gravity on; ends when the translational kinetic energy per
//                    particle is below ke_stop_j (tested every check_every_steps) or at
//                    settle_max_s
//   phase discharge  plug disabled and particle-wall histories reset (as LIGGGHTS re-creating its
//                    wall fix); ends when no particle centre is left in the funnel, or when the
//                    count in the funnel did not change over one check interval (clogged)
//   phase heap       until the kinetic energy criterion holds again, or heap_max_s
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <granule/analysis/angle_of_repose.hpp>
#include <granule/analysis/energy.hpp>
#include <granule/analysis/mass_flow.hpp>
#include <granule/granule.hpp>
#include <granule/io/checkpoint.hpp>
#include <granule/io/csv.hpp>
#include <granule/io/vtk.hpp>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "case_file.hpp"
#include "psd.hpp"

namespace hall {

/// A horizontal rectangular plate of zero thickness (the anchor's square base plate), touched on
/// either face and on its edges.
struct RectPlate {
  static constexpr std::string_view name = "rect_plate";
  granule::Vec3 centre = granule::Vec3::Zero();  ///< [m]
  double half_x = 0.0, half_y = 0.0;             ///< [m]
  template <class F>
  void for_each_contact(const granule::Vec3& c, double r, F&& emit) const {
    const double dz = c.z() - centre.z();
    if (std::abs(dz) >= r) return;
    const granule::Vec3 q{std::clamp(c.x(), centre.x() - half_x, centre.x() + half_x),
                          std::clamp(c.y(), centre.y() - half_y, centre.y() + half_y), centre.z()};
    const granule::Vec3 d = c - q;
    const double dist = d.norm();
    if (dist >= r || dist <= 1e-300) return;
    emit(granule::WallContact{d / dist, r - dist, q});
  }
};

using Walls = granule::WallSet<granule::Plane, granule::Disk, granule::Cylinder,
                               granule::ConeFrustum, RectPlate, granule::Mesh>;


enum class Phase { settle, discharge, heap, done };
inline const char* phase_name(Phase p) {
  switch (p) {
    case Phase::settle:
      return "settle";
    case Phase::discharge:
      return "discharge";
    case Phase::heap:
      return "heap";
    default:
      return "done";
  }
}

/// Derived geometry in metres (scaled), z up, orifice top at z = 0.
struct Geometry {
  double r_orifice, half_angle, r_top, h_cone, h_cyl, z_top, throat, z_exit, r_plug, z_plate,
      plate_half, z_count, r_count, dom_half, dom_zmin, dom_zmax, fill_lo, fill_hi;
  static Geometry from(const HallCase& c) {
    const double s = c.geometry_scale;
    Geometry g{};
    g.r_orifice = 0.5 * c.orifice_diameter_m * s;
    g.half_angle = c.cone_half_angle_deg * granule::pi / 180.0;
    g.r_top = c.top_radius_m * s;
    g.h_cone = (g.r_top - g.r_orifice) / std::tan(g.half_angle);
    g.h_cyl = c.cylinder_height_m * s;
    g.z_top = g.h_cone + g.h_cyl;
    g.throat = c.throat_length_m * s;
    g.z_exit = -g.throat;
    g.r_plug = c.plug_radius_m * s;
    g.z_plate = g.z_exit - c.drop_height_m * s;
    g.plate_half = c.plate_half_width_m * s;
    g.z_count = g.z_exit - c.count_depth_m * s;
    g.r_count = c.count_radius_m * s;
    g.dom_half = c.domain_half_width_m * s;
    g.dom_zmin = g.z_plate - c.domain_margin_m * s;
    g.dom_zmax = g.z_top + c.domain_margin_m * s;
    g.fill_lo = c.fill_bottom_m * s;
    g.fill_hi = c.fill_top_m * s;
    return g;
  }
  /// Largest centre distance from the axis for a sphere of radius r at height z inside the funnel.
  double inner_radius(double z, double r) const {
    if (z < h_cone) return r_orifice + z * std::tan(half_angle) - r / std::cos(half_angle);
    return r_top - r;
  }
};

/// Everything that changes during a run besides the Simulation itself.
struct RunState {
  Phase phase = Phase::settle;
  std::uint64_t phase_start_step = 0;
  double plug_open_s = -1.0;  ///< simulated time of plug removal [s]
  std::uint64_t plug_open_step = 0;
  double discharge_end_s = -1.0;  ///< when the discharge phase ended [s]
  double empty_s = -1.0;          ///< first flow sample with no particle left in the funnel [s]
  double end_s = -1.0;
  std::uint64_t in_funnel_prev = 0;
  std::uint64_t lost = 0;
  std::vector<granule::LostParticle> lost_list;  ///< every deleted particle: id, time, position
  bool clogged = false, settle_timeout = false, discharge_timeout = false, heap_timeout = false,
       stopped_early = false;
  double settle_ke_per_particle = 0.0, final_ke_per_particle = 0.0;
  double solid_fraction = 0.0;
  std::vector<granule::FlowSample> flow;
  granule::MassFlowCounter counter;
  std::uint64_t vtk_frames = 0;
  double next_vtk_s = 0.0;
  std::vector<granule::io::PvdCollection::Entry> pvd;
};

/// Counts particle centres inside the funnel region (cylinder of radius r_top from the orifice
/// exit to the top), as the anchor's LIGGGHTS region `rfun`.
inline std::uint64_t count_in_funnel(const granule::ParticleStore& ps, const Geometry& g) {
  std::uint64_t n = 0;
  const double *x = ps.position.col(0), *y = ps.position.col(1), *z = ps.position.col(2);
  for (std::size_t i = 0; i < ps.size(); ++i)
    if (z[i] >= g.z_exit && z[i] <= g.z_top && x[i] * x[i] + y[i] * y[i] <= g.r_top * g.r_top) ++n;
  return n;
}

struct Sphere {
  double x, y, z, r;
};

/// Reads 'id x y z radius' lines (SI); '#' starts a comment.
inline std::vector<Sphere> read_cloud(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CaseError("cloud_file", path, "cannot open the file");
  std::vector<Sphere> s;
  std::string line;
  std::size_t ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double id, x, y, z, r;
    if (!(ls >> id >> x >> y >> z >> r) || !(r > 0) || !std::isfinite(x + y + z + r))
      throw CaseError("cloud_file", path,
                      "line " + std::to_string(ln) + " is not 'id x y z radius' with radius > 0");
    s.push_back({x, y, z, r});
  }
  if (s.empty()) throw CaseError("cloud_file", path, "no particles in the file");
  return s;
}

/// Radii of the generated cloud from the PSD (simulated scale).
inline std::vector<double> generate_radii(const HallCase& c, std::vector<SizeClass>& classes) {
  const double s = c.particle_scale;
  const auto psd = SplitLogNormal::from_quantiles(c.d10_m * s, c.d50_m * s, c.d90_m * s);
  std::vector<double> r;
  const auto n = static_cast<std::uint64_t>(c.particles);
  if (c.psd_classes > 0) {
    classes = equal_volume_classes(psd, static_cast<int>(c.psd_classes));
    if (c.psd_as_number)
      for (auto& k : classes) k.number_fraction = k.volume_fraction;
    const auto cnt = class_counts(classes, n);
    for (std::size_t k = 0; k < classes.size(); ++k)
      r.insert(r.end(), cnt[k], 0.5 * classes[k].diameter);
  } else {
    std::mt19937_64 rng(static_cast<std::uint64_t>(c.seed) ^ 0x9e3779b97f4a7c15ull);
    if (c.psd_as_number) {
      std::uniform_real_distribution<double> u(c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * psd.volume_quantile(u(rng)));
    } else {
      ContinuousSampler smp(psd, c.psd_q_min, c.psd_q_max);
      for (std::uint64_t i = 0; i < n; ++i) r.push_back(0.5 * smp(rng));
    }
  }
  return r;
}

/// Random sequential placement without overlap inside the funnel, largest spheres first. When
/// the region is full it grows upwards (g.fill_hi, and the cylinder with it); returns the spheres.
inline std::vector<Sphere> generate_cloud(std::vector<double> radii, Geometry& g,
                                          std::uint64_t seed) {
  std::sort(radii.begin(), radii.end(), std::greater<>());
  const double rmax = radii.front();
  const double h = 2 * rmax;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  auto key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return ((i + 1048576) << 42) | ((j + 1048576) << 21) | (k + 1048576);
  };
  auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / h)); };
  std::vector<Sphere> out;
  out.reserve(radii.size());
  const double gap = 1.001;
  g.fill_hi = std::min(g.fill_hi, g.z_top - rmax);  // the region starts inside the funnel
  for (double r : radii) {
    bool placed = false;
    for (int attempt = 0; !placed; ++attempt) {
      if (attempt > 0 && attempt % 3000 == 0) {  // full: grow the region upwards
        g.fill_hi += rmax;
        if (g.fill_hi + rmax > g.z_top) {
          g.h_cyl = g.fill_hi + 2 * rmax - g.h_cone;
          const double margin = g.dom_zmax - g.z_top;
          g.z_top = g.h_cone + g.h_cyl;
          g.dom_zmax = g.z_top + margin;
        }
      }
      const double zlo = std::max(g.fill_lo + r, r * 1.01);
      const double z = zlo + u(rng) * std::max(0.0, g.fill_hi - zlo);
      const double rho_max = g.inner_radius(z, r) / gap;
      if (!(rho_max > 0)) continue;
      const double rho = rho_max * std::sqrt(u(rng)), phi = 2 * granule::pi * u(rng);
      const double x = rho * std::cos(phi), y = rho * std::sin(phi);
      const std::int64_t ci = cell(x), cj = cell(y), ck = cell(z);
      bool ok = true;
      for (std::int64_t a = -1; a <= 1 && ok; ++a)
        for (std::int64_t b = -1; b <= 1 && ok; ++b)
          for (std::int64_t d = -1; d <= 1 && ok; ++d) {
            const auto it = grid.find(key(ci + a, cj + b, ck + d));
            if (it == grid.end()) continue;
            for (std::uint32_t q : it->second) {
              const Sphere& o = out[q];
              const double dx = x - o.x, dy = y - o.y, dz = z - o.z, rs = (r + o.r) * gap;
              if (dx * dx + dy * dy + dz * dz < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      grid[key(ci, cj, ck)].push_back(static_cast<std::uint32_t>(out.size()));
      out.push_back({x, y, z, r});
      placed = true;
    }
  }
  return out;
}

/// Solid fraction of the settled fill: Monte-Carlo points in the interior of the fill (inside
/// the funnel at least one d50 from the walls, from 2 d50 above the orifice to 2 d50 below the
/// fill top, the 99th percentile of centre heights), fraction covered by a sphere.
inline double measure_solid_fraction(const granule::ParticleStore& ps, const Geometry& g,
                                     double d50, std::uint64_t seed) {
  const std::size_t n = ps.size();
  std::vector<double> zs;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (ps.position.col(2)[i] > g.z_exit)
      zs.push_back(ps.position.col(2)[i]), rmax = std::max(rmax, ps.radius[i]);
  if (zs.size() < 100) return 0.0;
  std::sort(zs.begin(), zs.end());
  const double z_hi = zs[zs.size() * 99 / 100] - 2 * d50, z_lo = 2 * d50;
  if (!(z_hi > z_lo)) return 0.0;
  const double h = 2 * rmax;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid;
  auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / h)); };
  auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return ((i + 1048576) << 42) | ((j + 1048576) << 21) | (k + 1048576);
  };
  for (std::size_t i = 0; i < n; ++i)
    grid[key(cell(ps.position.col(0)[i]), cell(ps.position.col(1)[i]), cell(ps.position.col(2)[i]))]
        .push_back(static_cast<std::uint32_t>(i));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t hits = 0, tries = 0;
  while (tries < 40000) {
    const double z = z_lo + u(rng) * (z_hi - z_lo);
    const double x = (2 * u(rng) - 1) * g.r_top, y = (2 * u(rng) - 1) * g.r_top;
    const double lim = g.inner_radius(z, d50);
    if (!(lim > 0) || x * x + y * y > lim * lim) continue;
    ++tries;
    bool in = false;
    for (std::int64_t a = -1; a <= 1 && !in; ++a)
      for (std::int64_t b = -1; b <= 1 && !in; ++b)
        for (std::int64_t d = -1; d <= 1 && !in; ++d) {
          const auto it = grid.find(key(cell(x) + a, cell(y) + b, cell(z) + d));
          if (it == grid.end()) continue;
          for (std::uint32_t q : it->second) {
            const double dx = x - ps.position.col(0)[q], dy = y - ps.position.col(1)[q],
                         dz = z - ps.position.col(2)[q];
            if (dx * dx + dy * dy + dz * dz < ps.radius[q] * ps.radius[q]) {
              in = true;
              break;
            }
          }
        }
    hits += in;
  }
  return static_cast<double>(hits) / static_cast<double>(tries);
}

/// Angle of repose of the heap: the spheres more than one d50 below the orifice exit, with the
/// case's aor_* options (bins and foot height in simulated d50).
inline granule::ReposeResult heap_angle(const HallCase& c, const Geometry& g,
                                        const std::vector<Sphere>& s) {
  std::vector<double> x, y, z, r;
  const double d50 = c.d50_m * c.particle_scale;
  for (const Sphere& p : s) {
    if (p.z > g.z_exit - d50) continue;  // still in or at the funnel
    x.push_back(p.x), y.push_back(p.y), z.push_back(p.z), r.push_back(p.r);
  }
  granule::ReposeOptions o;
  o.sectors = static_cast<int>(c.aor_sectors);
  o.bin = c.aor_bin_d50 * d50;
  o.foot_height = c.aor_foot_d50 * d50;
  o.fit_lo = c.aor_fit_lo;
  o.fit_hi = c.aor_fit_hi;
  return granule::angle_of_repose(x, y, z, r, g.z_plate, o);
}

/// Reads the x, y, z, radius columns of a final_particles.csv (any column order).
inline std::vector<Sphere> read_particles_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CaseError("--reanalyse", path, "cannot open the file");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream hs(line);
    std::string h;
    while (std::getline(hs, h, ',')) head.push_back(h);
  }
  int col[4] = {-1, -1, -1, -1};
  const char* names[4] = {"x", "y", "z", "radius"};
  for (int k = 0; k < 4; ++k)
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == names[k]) col[k] = static_cast<int>(i);
  for (int k = 0; k < 4; ++k)
    if (col[k] < 0) throw CaseError("--reanalyse", path, std::string("no column ") + names[k]);
  std::vector<Sphere> out;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    std::string f;
    while (std::getline(ls, f, ',')) v.push_back(std::strtod(f.c_str(), nullptr));
    if (v.size() < head.size()) continue;
    out.push_back({v[col[0]], v[col[1]], v[col[2]], v[col[3]]});
  }
  return out;
}

/// Passes the thread count to the core when it has a thread setting; returns the threads used.
template <class S>
int set_threads_if_supported(S& sim, int n) {
  if constexpr (requires { sim.set_threads(n); sim.threads(); }) {
    sim.set_threads(n);
    return sim.threads();
  } else if constexpr (requires { sim.set_threads(n); }) {
    sim.set_threads(n);
    return n;
  } else {
    if (n > 1)
      std::fprintf(
          stderr,
          "hall_flow: note: this build of the core is single-threaded; threads = %d ignored\n", n);
    return 1;
  }
}

/// One run of the virtual Hall flow meter.
/// One Hall-meter run with Hertz + Mindlin + the rolling law `Rolling` (granule::Cdt or
/// granule::Epsd; key rolling_model).
template <class Rolling>
class HallRunT {
 public:
  using Model = granule::Contact<granule::Hertz, granule::Mindlin, Rolling>;
  using Sim = granule::Simulation<Model, granule::VelocityVerlet,
                                  granule::VerletList<granule::CellGrid>, Walls>;

  HallRunT(const HallCase& c, std::string out_dir)
      : case_(c),
        out_(std::move(out_dir)),
        g_(Geometry::from(c)),
        sim_(granule::Config{.dt = c.dt_s > 0 ? c.dt_s : 1.0,
                             .gravity = {0, 0, -c.gravity_m_s2},
                             .rayleigh_fraction = c.dt_warn_fraction,
                             .strict_timestep = false,
                             .timestep_warning = false},
             make_model(c), granule::VelocityVerlet{},
             granule::VerletList<granule::CellGrid>(c.skin_m, cells(c))) {}

  /// The neighbour search's cells: uniform (the default) or size-aware (case key size_aware_cells).
  static granule::CellGrid cells(const HallCase& c) {
    granule::CellGrid g;
    g.size_aware = c.size_aware_cells;
    return g;
  }

  /// Builds walls and particles, checks the time step and the orifice against the particles.
  void setup() {
    using namespace granule;
    const HallCase& c = case_;
    threads_used_ = set_threads_if_supported(sim_, static_cast<int>(c.threads));
    // particles
    std::vector<Sphere> cloud;
    if (!c.cloud_file.empty()) {
      cloud = read_cloud(c.cloud_file);
    } else {
      const auto radii = generate_radii(c, classes_);
      const double fill0 =
          std::min(g_.fill_hi, g_.z_top - *std::max_element(radii.begin(), radii.end()));
      cloud = generate_cloud(radii, g_, static_cast<std::uint64_t>(c.seed));
      fill_grown_ = g_.fill_hi - fill0;
    }
    double rmin = 1e300, rmax = 0;
    for (const Sphere& s : cloud) rmin = std::min(rmin, s.r), rmax = std::max(rmax, s.r);
    r_min_ = rmin;
    r_max_ = rmax;
    if (!(2 * g_.r_orifice > 2 * rmax))
      throw CaseError(
          "orifice_diameter_m", std::to_string(2 * g_.r_orifice),
          "the orifice (x geometry_scale) is not larger than the largest particle (diameter " +
              std::to_string(2 * rmax) + " m)");
    const Material mat{.young = c.young_pa, .poisson = c.poisson, .density = c.density_kg_m3};
    t_rayleigh_ = granule::rayleigh_time(rmin, mat);
    dt_ = c.dt_s > 0 ? c.dt_s : c.dt_rayleigh_fraction * t_rayleigh_;
    char buf[160], why[320];
    std::snprintf(buf, sizeof buf, "%.4g", dt_);
    std::snprintf(why, sizeof why,
                  "time step is %.3g x the Rayleigh time %.4g s of the smallest particle, above "
                  "dt_error_fraction = %g (unstable); lower dt_s or soften young_pa",
                  dt_ / t_rayleigh_, t_rayleigh_, c.dt_error_fraction);
    if (dt_ > c.dt_error_fraction * t_rayleigh_) throw CaseError("dt_s", buf, why);
    if (dt_ > c.dt_warn_fraction * t_rayleigh_)
      std::fprintf(
          stderr,
          "hall_flow: warning: dt_s = %s s is %.2f x the Rayleigh time %.4g s (above %.2f)\n", buf,
          dt_ / t_rayleigh_, t_rayleigh_, c.dt_warn_fraction);
    sim_.set_dt(dt_);
    const MaterialId pm = sim_.add_material(mat);
    const MaterialId wm = sim_.add_material(mat);
    sim_.set_pair(pm, pm,
                  {.restitution = c.restitution, .sliding = c.sliding, .rolling = c.rolling});
    sim_.set_pair(pm, wm,
                  {.restitution = c.wall_restitution.value_or(c.restitution),
                   .sliding = c.wall_sliding.value_or(c.sliding),
                   .rolling = c.wall_rolling.value_or(c.rolling)});
    sim_.set_pair(wm, wm,
                  {.restitution = c.restitution, .sliding = c.sliding, .rolling = c.rolling});
    // walls: cone, cylinder on top, optional throat, plug at the exit, base plate; or the funnel
    // and plug as triangle meshes (geometry = stl), the plate staying analytic
    if (c.geometry == "stl") {
      for (const char* f : {"/funnel.stl", "/plug.stl"})
        if (!std::filesystem::exists(c.stl_dir + f))
          throw CaseError("stl_dir", c.stl_dir, std::string("no ") + (f + 1) + " in this folder");
      sim_.add_wall(Mesh::from_stl(c.stl_dir + "/funnel.stl"), wm);
      plug_ = sim_.add_wall(Mesh::from_stl(c.stl_dir + "/plug.stl"), wm);
    } else {
    sim_.add_wall(ConeFrustum{.apex_side = Vec3::Zero(),
                              .axis = Vec3::UnitZ(),
                              .small_radius = g_.r_orifice,
                              .large_radius = g_.r_top,
                              .half_angle = g_.half_angle},
                  wm);
    if (g_.h_cyl > 0)
      sim_.add_wall(Cylinder{.base = {0, 0, g_.h_cone},
                             .axis = Vec3::UnitZ(),
                             .radius = g_.r_top,
                             .length = g_.h_cyl},
                    wm);
    if (g_.throat > 0)
      sim_.add_wall(Cylinder{.base = {0, 0, g_.z_exit},
                             .axis = Vec3::UnitZ(),
                             .radius = g_.r_orifice,
                             .length = g_.throat},
                    wm);
    plug_ = sim_.add_wall(
        Disk{.centre = {0, 0, g_.z_exit}, .normal = Vec3::UnitZ(), .radius = g_.r_plug}, wm);
    }
    sim_.add_wall(
        RectPlate{.centre = {0, 0, g_.z_plate}, .half_x = g_.plate_half, .half_y = g_.plate_half},
        wm);
    for (const Sphere& s : cloud)
      sim_.add_particle({.position = {s.x, s.y, s.z},
                         .velocity = Vec3::Zero(),
                         .angular_velocity = Vec3::Zero(),
                         .radius = s.r,
                         .material = pm});
    created_ = cloud.size();
    std::vector<double> d;
    for (const Sphere& s : cloud)
      d.push_back(2 * s.r), mass0_ += 4.0 / 3.0 * pi * s.r * s.r * s.r * c.density_kg_m3;
    const double q[] = {0.1, 0.5, 0.9};
    realised_ = volume_quantiles(d, q);
    st_.counter = MassFlowCounter(g_.z_count, 0.0, 0.0, g_.r_count);
    st_.in_funnel_prev = count_in_funnel(sim_.particles(), g_);
    std::filesystem::create_directories(out_);
    if (c.vtk_every_s > 0) {
      std::filesystem::create_directories(out_ + "/vtk");
      write_surfaces();
      snapshot();  // the starting cloud, at t = 0
    }
    wall0_ = std::chrono::steady_clock::now();
    last_progress_ = wall0_;
  }

  /// One time step and its bookkeeping; false once the run has ended.
  bool advance() {
    if (st_.phase == Phase::done) return false;
    sim_.step();
    const std::uint64_t k = sim_.steps() - st_.phase_start_step;
    const double t = sim_.time();
    if (st_.phase != Phase::settle) st_.counter.update(sim_.particles());
    if (sim_.steps() % 100 == 0) delete_outside();
    // the record runs on through the heap phase (as the anchor's `fix print`): particles between
    // the exit and the counting plane when the funnel empties are still counted
    if (st_.phase != Phase::settle && (sim_.steps() - st_.plug_open_step) % record_steps() == 0)
      record();
    if (case_.vtk_every_s > 0 && t + 0.5 * dt_ >= st_.next_vtk_s) snapshot();
    if (k % static_cast<std::uint64_t>(case_.check_every_steps) == 0) check_phase(k);
    if (case_.stop_at_s > 0 && t >= case_.stop_at_s - 0.5 * dt_ && st_.phase != Phase::done) {
      st_.stopped_early = true;
      end_run();
    }
    if (case_.progress_every_s > 0) progress(false);
    return st_.phase != Phase::done;
  }

  void run() {
    while (advance()) {
    }
    if (case_.progress_every_s > 0) progress(true);
  }

  // ---- checkpoint / restart ---------------------------------------------------------------
  /// Writes DIR's checkpoint: the whole simulation plus this run's phase, counters and
  /// measurement state, atomically (granule::save_checkpoint).
  void save_checkpoint(const std::string& path) {
    granule::CheckpointWriter w;
    const RunState& s = st_;
    w.put(s.phase), w.put(s.phase_start_step), w.put(s.plug_open_s), w.put(s.plug_open_step);
    w.put(s.discharge_end_s), w.put(s.empty_s), w.put(s.end_s), w.put(s.in_funnel_prev);
    w.put(s.lost);
    w.put_vector(s.lost_list);
    for (bool b : {s.clogged, s.settle_timeout, s.discharge_timeout, s.heap_timeout, s.stopped_early})
      w.put<std::uint8_t>(b ? 1 : 0);
    w.put(s.settle_ke_per_particle), w.put(s.final_ke_per_particle), w.put(s.solid_fraction);
    w.put_vector(s.flow);
    w.put_vector(s.counter.previous_heights()), w.put_vector(s.counter.counted_flags());
    w.put(s.counter.mass()), w.put(s.counter.count()), w.put<std::uint8_t>(s.counter.armed());
    w.put(s.vtk_frames), w.put(s.next_vtk_s);
    w.put<std::uint64_t>(s.pvd.size());
    for (const auto& e : s.pvd) w.put(e.time), w.put_string(e.file), w.put(e.part);
    granule::save_checkpoint(path, sim_, w.bytes());
  }
  /// Restores a checkpoint written by save_checkpoint into a run set up from the same case.
  void load_checkpoint(const std::string& path) {
    const std::vector<std::byte> user = granule::load_checkpoint(path, sim_);
    granule::CheckpointReader r(user);
    RunState s;
    r.get(s.phase), r.get(s.phase_start_step), r.get(s.plug_open_s), r.get(s.plug_open_step);
    r.get(s.discharge_end_s), r.get(s.empty_s), r.get(s.end_s), r.get(s.in_funnel_prev);
    r.get(s.lost);
    r.get_vector(s.lost_list);
    for (bool* b : {&s.clogged, &s.settle_timeout, &s.discharge_timeout, &s.heap_timeout, &s.stopped_early})
      *b = r.get<std::uint8_t>() != 0;
    r.get(s.settle_ke_per_particle), r.get(s.final_ke_per_particle), r.get(s.solid_fraction);
    r.get_vector(s.flow);
    std::vector<double> prev_z;
    std::vector<unsigned char> counted;
    r.get_vector(prev_z), r.get_vector(counted);
    const double mass = r.get<double>();
    const auto count = r.get<std::uint64_t>();
    const bool armed = r.get<std::uint8_t>() != 0;
    s.counter = st_.counter;  // the plane geometry comes from the case
    s.counter.restore(std::move(prev_z), std::move(counted), mass, count, armed);
    r.get(s.vtk_frames), r.get(s.next_vtk_s);
    const auto frames = r.get<std::uint64_t>();
    if (frames > r.remaining()) throw granule::CheckpointError("checkpoint: bad snapshot list");
    for (std::uint64_t k = 0; k < frames; ++k) {
      granule::io::PvdCollection::Entry e{};
      r.get(e.time);
      e.file = r.get_string();
      r.get(e.part);
      s.pvd.push_back(std::move(e));
    }
    st_ = std::move(s);
    if (case_.vtk_every_s > 0) {  // the collection file lists exactly the restored frames
      granule::io::PvdCollection pvd(out_ + "/particles.pvd");
      pvd.restore(st_.pvd);
      pvd.write();
    }
  }

  // ---- results --------------------------------------------------------------------------
  const RunState& state() const { return st_; }
  RunState& state() { return st_; }
  Sim& sim() { return sim_; }
  const Geometry& geometry() const { return g_; }
  /// CPU time of this process (user + system) [s]: the cost on a shared machine.
  static double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  double wall_seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  }

  nlohmann::json summary(double wall_time) const {
    using nlohmann::json;
    const HallCase& c = case_;
    json j;
    const auto steady = granule::steady_rate(st_.flow, c.steady_lo, c.steady_hi);
    const double q = steady.rate;  // kg/s
    const double d50_sim = c.d50_m * c.particle_scale, D_sim = 2 * g_.r_orifice;
    const double rho_b =
        c.bulk_density_kg_m3 > 0 ? c.bulk_density_kg_m3 : st_.solid_fraction * c.density_kg_m3;
    const double sg = std::sqrt(c.gravity_m_s2);
    const double geo_sim = std::pow(D_sim - c.beverloo_k * d50_sim, 2.5);
    const double geo_real = std::pow(c.hall_orifice_m - c.beverloo_k * c.d50_m, 2.5);
    const double C = (q > 0 && rho_b > 0) ? q / (rho_b * sg * geo_sim) : 0.0;
    const double q_real = C * rho_b * sg * geo_real;
    const double hall = q_real > 0 ? c.hall_mass_g * 1e-3 / q_real : 0.0;
    const auto aor = angle_of_repose();
    auto nul = [](double v, bool ok) { return ok ? json(v) : json(nullptr); };
    j["particles"] = created_;
    j["particles_lost"] = st_.lost;
    json lost = json::array();
    for (const auto& l : st_.lost_list)
      lost.push_back({{"id", static_cast<std::uint64_t>(l.id)},
                      {"time_s", l.time},
                      {"position_m", {l.position.x(), l.position.y(), l.position.z()}},
                      {"radius_m", l.radius}});
    j["lost_particles"] = lost;  // every particle deleted for leaving the domain
    j["mass_flow_rate_g_s"] = nul(q * 1e3, q > 0);
    j["hall_s_per_50g"] = nul(hall, hall > 0);
    j["aor_deg"] = {{"min", nul(aor.min_deg, aor.valid)},
                    {"mean", nul(aor.mean_deg, aor.valid)},
                    {"max", nul(aor.max_deg, aor.valid)}};
    j["plug_open_s"] = nul(st_.plug_open_s, st_.plug_open_s >= 0);
    j["flow_end_s"] = nul(st_.empty_s - st_.plug_open_s, st_.empty_s >= 0);
    j["sim_time_s"] = sim_.time();
    j["wall_time_s"] = wall_time;
    j["cpu_time_s"] = cpu_seconds();
    j["steps"] = sim_.steps();
    j["threads"] = threads_used_;
    j["status"] = st_.stopped_early ? "stopped_at_stop_at_s" : st_.clogged ? "clogged" : "complete";
    j["clogged"] = st_.clogged;
    j["timeouts"] = {{"settle", st_.settle_timeout},
                     {"discharge", st_.discharge_timeout},
                     {"heap", st_.heap_timeout}};
    j["mass_total_kg"] = mass0_;
    j["mass_out_kg"] = st_.counter.mass();
    j["count_out"] = st_.counter.count();
    j["steady_flow"] = {{"rule",
                         "least-squares slope of cumulative mass vs time over the samples between "
                         "steady_lo and steady_hi of the total mass out"},
                        {"t_begin_s", steady.t_begin},
                        {"t_end_s", steady.t_end},
                        {"samples", steady.samples},
                        {"r2", steady.r2},
                        {"number_rate_per_s", number_rate()}};
    j["beverloo"] = {{"law",
                      "Q = C rho_b sqrt(g) (D - k d)^2.5, C fitted from the simulated Q, applied "
                      "to the real funnel"},
                     {"C", C},
                     {"k", c.beverloo_k},
                     {"D_sim_m", D_sim},
                     {"d_sim_m", d50_sim},
                     {"D_real_m", c.hall_orifice_m},
                     {"d_real_m", c.d50_m},
                     {"bulk_density_kg_m3", rho_b},
                     {"solid_fraction_settled", st_.solid_fraction},
                     {"mass_flow_rate_real_g_s", q_real * 1e3},
                     {"d", "d50 (volume-based)"}};
    j["aor_detail"] = {
        {"method",
         "polar grid around the median (x, y); sectors x radial bins; cell height max(z + r) above "
         "the plate; foot = first bin with median height < aor_foot_d50 d50; per-sector line fit "
         "over [aor_fit_lo, aor_fit_hi] x foot radius"},
        {"sectors_deg", aor.sector_deg},
        {"foot_radius_m", aor.foot_radius},
        {"heap_height_m", aor.height},
        {"axis_xy_m", {aor.axis_x, aor.axis_y}},
        {"particles", aor.particles}};
    json psd = {
        {"model",
         std::string(c.psd_classes > 0 ? "split log-normal (volume), equal-volume classes"
                                       : "split log-normal (volume), continuous sampling") +
             (c.psd_as_number ? "; volume fractions used as number fractions (psd_as_number)"
                              : "; converted to numbers (fraction ~ volume / d^3)")},
        {"sigma_ln_below", std::log(c.d50_m / c.d10_m) / z90},
        {"sigma_ln_above", std::log(c.d90_m / c.d50_m) / z90},
        {"realised_d10_m", realised_[0]},
        {"realised_d50_m", realised_[1]},
        {"realised_d90_m", realised_[2]},
        {"realised_real_d10_m", realised_[0] / c.particle_scale},
        {"realised_real_d50_m", realised_[1] / c.particle_scale},
        {"realised_real_d90_m", realised_[2] / c.particle_scale},
        {"d_min_m", 2 * r_min_},
        {"d_max_m", 2 * r_max_},
        {"source", c.cloud_file.empty() ? "generated" : c.cloud_file}};
    json cl = json::array();
    for (const auto& s : classes_)
      cl.push_back({{"d_m", s.diameter},
                    {"volume_fraction", s.volume_fraction},
                    {"number_fraction", s.number_fraction}});
    psd["classes"] = cl;
    j["psd"] = psd;
    j["time_step"] = {{"dt_s", dt_},
                      {"rayleigh_time_s", t_rayleigh_},
                      {"dt_over_rayleigh", dt_ / t_rayleigh_},
                      {"young_pa", c.young_pa},
                      {"softened", c.young_pa < 1e11}};
    j["geometry_derived_m"] = {
        {"orifice_radius", g_.r_orifice},  {"cone_height", g_.h_cone},
        {"cylinder_height", g_.h_cyl},     {"funnel_top_z", g_.z_top},
        {"plate_z", g_.z_plate},           {"count_plane_z", g_.z_count},
        {"fill_region_top_m", g_.fill_hi}, {"fill_region_grown_m", std::max(0.0, fill_grown_)}};
    j["phase_end_s"] = {{"settle", nul(st_.plug_open_s, st_.plug_open_s >= 0)},
                        {"discharge", nul(st_.discharge_end_s, st_.discharge_end_s >= 0)},
                        {"end", st_.end_s}};
    j["ke_per_particle_j"] = {{"at_plug_removal", st_.settle_ke_per_particle},
                              {"at_end", st_.final_ke_per_particle}};
    j["cost_us_per_particle_step"] =
        created_ > 0 && sim_.steps() > 0
            ? wall_time * 1e6 / (static_cast<double>(created_) * sim_.steps())
            : 0.0;
    j["wall_seconds_per_simulated_second"] = sim_.time() > 0 ? wall_time / sim_.time() : 0.0;
    j["cpu_seconds_per_simulated_second"] = sim_.time() > 0 ? cpu_seconds() / sim_.time() : 0.0;
    j["cpu_us_per_particle_step"] =
        created_ > 0 && sim_.steps() > 0
            ? cpu_seconds() * 1e6 / (static_cast<double>(created_) * sim_.steps())
            : 0.0;
    j["inputs"] = to_json(c);
    return j;
  }

  granule::ReposeResult angle_of_repose() const {
    const auto& ps = sim_.particles();
    std::vector<Sphere> s;
    for (std::size_t i = 0; i < ps.size(); ++i)
      s.push_back(
          {ps.position.col(0)[i], ps.position.col(1)[i], ps.position.col(2)[i], ps.radius[i]});
    return heap_angle(case_, g_, s);
  }

  void write_outputs(const nlohmann::json& summary) const {
    {
      std::ofstream f(out_ + "/summary.json");
      f << summary.dump(2) << "\n";
      if (!f) throw granule::Error("cannot write " + out_ + "/summary.json");
    }
    {
      granule::io::CsvWriter w(out_ + "/flow.csv",
                               "time_s,mass_out_kg,count_out,mass_rate_kg_s,count_rate_per_s");
      for (std::size_t k = 0; k < st_.flow.size(); ++k) {
        const auto& s = st_.flow[k];
        double mr = 0, nr = 0;
        if (k > 0) {
          const auto& p = st_.flow[k - 1];
          mr = (s.mass - p.mass) / (s.time - p.time);
          nr = static_cast<double>(s.count - p.count) / (s.time - p.time);
        }
        w.row({s.time, s.mass, static_cast<double>(s.count), mr, nr});
      }
    }
    {
      granule::io::CsvWriter w(out_ + "/final_particles.csv", "x,y,z,radius,vx,vy,vz,id");
      const auto& ps = sim_.particles();
      for (std::size_t i = 0; i < ps.size(); ++i) {
        const auto xx = ps.position.get(i), v = ps.velocity.get(i);
        w.row({xx.x(), xx.y(), xx.z(), ps.radius[i], v.x(), v.y(), v.z(),
               static_cast<double>(ps.id[i])});
      }
    }
  }

 private:
  static Model make_model(const HallCase& c) {
    Model m;
    m.normal.limit_force = c.limit_force;
    return m;
  }
  std::uint64_t record_steps() const {
    return std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(case_.flow_interval_s / dt_)));
  }
  double ke_per_particle() const {
    const auto& ps = sim_.particles();
    return ps.size() ? granule::translational_kinetic_energy(ps) / static_cast<double>(ps.size())
                     : 0.0;
  }
  double number_rate() const {
    // count rate over the same window as the steady mass rate
    const auto steady = granule::steady_rate(st_.flow, case_.steady_lo, case_.steady_hi);
    std::vector<double> t, n;
    for (const auto& s : st_.flow)
      if (s.time >= steady.t_begin && s.time <= steady.t_end)
        t.push_back(s.time), n.push_back(static_cast<double>(s.count));
    return granule::fit_line(t, n).slope;
  }

  void record() {
    const std::uint64_t in = count_in_funnel(sim_.particles(), g_);
    st_.flow.push_back({sim_.time(), st_.counter.mass(), st_.counter.count(), in});
    if (in == 0 && st_.empty_s < 0) st_.empty_s = sim_.time();
  }

  void delete_outside() {
    const auto& ps = sim_.particles();
    std::vector<granule::ParticleId> gone;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const double x = ps.position.col(0)[i], y = ps.position.col(1)[i], z = ps.position.col(2)[i];
      if (std::abs(x) > g_.dom_half || std::abs(y) > g_.dom_half || z < g_.dom_zmin ||
          z > g_.dom_zmax || !std::isfinite(x + y + z)) {
        gone.push_back(ps.id_at(i));
        st_.lost_list.push_back({ps.id_at(i), sim_.time(), sim_.steps(), ps.position.get(i),
                                 ps.velocity.get(i), ps.radius[i], ps.mass[i]});
      }
    }
    for (auto id : gone) sim_.remove_particle(id);
    st_.lost += gone.size();
  }

  void open_plug() {
    st_.settle_ke_per_particle = ke_per_particle();
    st_.solid_fraction =
        measure_solid_fraction(sim_.particles(), g_, case_.d50_m * case_.particle_scale,
                               static_cast<std::uint64_t>(case_.seed) + 7);
    sim_.set_wall_enabled(plug_, false);
    sim_.reset_wall_histories();  // LIGGGHTS re-creates its wall fix here
    st_.counter.arm(sim_.particles());
    st_.plug_open_s = sim_.time();
    st_.plug_open_step = sim_.steps();
    st_.phase = Phase::discharge;
    st_.phase_start_step = sim_.steps();
    st_.in_funnel_prev = count_in_funnel(sim_.particles(), g_);
    record();
  }

  void check_phase(std::uint64_t k) {
    const double phase_time = static_cast<double>(k) * dt_;
    switch (st_.phase) {
      case Phase::settle:
        if (ke_per_particle() < case_.ke_stop_j) {
          open_plug();
        } else if (phase_time >= case_.settle_max_s - 0.5 * dt_) {
          st_.settle_timeout = true;
          open_plug();
        }
        break;
      case Phase::discharge: {
        const std::uint64_t in = count_in_funnel(sim_.particles(), g_);
        const bool empty = in == 0, stuck = in == st_.in_funnel_prev;
        st_.in_funnel_prev = in;
        if (empty || stuck || phase_time >= case_.discharge_max_s - 0.5 * dt_) {
          st_.clogged = !empty && stuck;
          st_.discharge_timeout = !empty && !stuck;
          st_.discharge_end_s = sim_.time();
          st_.phase = Phase::heap;
          st_.phase_start_step = sim_.steps();
        }
        break;
      }
      case Phase::heap:
        if (ke_per_particle() < case_.ke_stop_j) {
          end_run();
        } else if (phase_time >= case_.heap_max_s - 0.5 * dt_) {
          st_.heap_timeout = true;
          end_run();
        }
        break;
      default:
        break;
    }
  }

  void end_run() {
    st_.final_ke_per_particle = ke_per_particle();
    st_.end_s = sim_.time();
    st_.phase = Phase::done;
    if (case_.vtk_every_s > 0) snapshot();
  }

  void snapshot() {
    char name[64];
    std::snprintf(name, sizeof name, "vtk/particles_%05llu.vtu",
                  static_cast<unsigned long long>(st_.vtk_frames));
    granule::io::write_particles_vtu(out_ + "/" + name, sim_.particles(), vtk_encoding());
    st_.pvd.push_back({sim_.time(), name, 0});
    granule::io::PvdCollection pvd(out_ + "/particles.pvd");
    pvd.restore(st_.pvd);
    pvd.write();
    ++st_.vtk_frames;
    st_.next_vtk_s = sim_.time() + case_.vtk_every_s;
  }
  granule::io::VtkEncoding vtk_encoding() const {
    return case_.vtk_format == "ascii" ? granule::io::VtkEncoding::ascii
                                       : granule::io::VtkEncoding::binary;
  }
  void write_surfaces() const {
    using granule::Vec3;
    granule::io::SurfaceMesh funnel, plug;
    const int nth = 72;
    funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g_.r_orifice, 0.0, g_.r_top, g_.h_cone, nth,
                        0);
    if (g_.h_cyl > 0)
      funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g_.r_top, g_.h_cone, g_.r_top, g_.z_top, nth,
                          1);
    if (g_.throat > 0)
      funnel.add_revolved(Vec3::Zero(), Vec3::UnitZ(), g_.r_orifice, g_.z_exit, g_.r_orifice, 0.0,
                          nth, 2);
    funnel.add_rectangle(0, 0, g_.z_plate, g_.plate_half, g_.plate_half, 3);
    plug.add_revolved(Vec3::Zero(), Vec3::UnitZ(), 0.0, g_.z_exit, g_.r_plug, g_.z_exit, nth, 4);
    granule::io::write_surface_vtp(out_ + "/funnel.vtp", funnel, vtk_encoding());
    granule::io::write_surface_vtp(out_ + "/plug.vtp", plug, vtk_encoding());
  }

  void progress(bool final) {
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_progress_).count();
    if (!final && since < case_.progress_every_s) return;
    const double steps_s = static_cast<double>(sim_.steps() - last_steps_) / std::max(1e-9, since);
    last_progress_ = now;
    last_steps_ = sim_.steps();
    // ETA: remaining simulated time guessed per phase, at the current rate
    double remaining = 0;
    const double t = sim_.time();
    const double m_left = mass0_ - st_.counter.mass();
    const double rate_guess = st_.flow.size() > 20
                                  ? (st_.flow.back().mass - st_.flow[st_.flow.size() - 20].mass) /
                                        (st_.flow.back().time - st_.flow[st_.flow.size() - 20].time)
                                  : 0.0;
    switch (st_.phase) {
      case Phase::settle:
        remaining = std::max(0.0, 0.2 - t) + 0.5 + 0.15;
        break;
      case Phase::discharge:
        remaining = (rate_guess > 0 ? m_left / rate_guess : 0.3) + 0.15;
        break;
      case Phase::heap:
        remaining = std::max(0.0, case_.heap_max_s - (t - st_.discharge_end_s)) * 0.5;
        break;
      default:
        break;
    }
    if (case_.stop_at_s > 0) remaining = std::min(remaining, std::max(0.0, case_.stop_at_s - t));
    const double eta = remaining / dt_ / std::max(1.0, steps_s);
    std::fprintf(stderr,
                 "[%-9s] t = %.4f s  step %llu  %.0f steps/s  passed %llu/%zu  in funnel %llu  "
                 "lost %llu  ETA ~%.0f s%s\n",
                 phase_name(st_.phase), t, static_cast<unsigned long long>(sim_.steps()), steps_s,
                 static_cast<unsigned long long>(st_.counter.count()), created_,
                 static_cast<unsigned long long>(count_in_funnel(sim_.particles(), g_)),
                 static_cast<unsigned long long>(st_.lost), final ? 0.0 : eta,
                 final ? "  (finished)" : "");
  }

  HallCase case_;
  std::string out_;
  Geometry g_;
  Sim sim_;
  RunState st_;
  granule::WallId plug_{};
  std::vector<SizeClass> classes_;
  std::vector<double> realised_{0, 0, 0};
  double r_min_ = 0, r_max_ = 0, dt_ = 0, t_rayleigh_ = 0, mass0_ = 0, fill_grown_ = 0;
  std::size_t created_ = 0;
  int threads_used_ = 1;
  std::chrono::steady_clock::time_point wall0_, last_progress_;
  std::uint64_t last_steps_ = 0;
};

using HallRun = HallRunT<granule::Cdt>;

}  // namespace hall
