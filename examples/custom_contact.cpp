// SPDX-License-Identifier: MIT
// User-defined laws, written outside include/ and plugged into the library's Contact<>:
//  - CohesiveHooke, a normal law: a linear spring-dashpot (damping from the restitution
//    coefficient, exact for a linear oscillator) plus a constant pull-off force F_c = 3/2 pi w R*,
//    the JKR pull-off force (Johnson, Kendall, Roberts 1971, Proc. R. Soc. A 324:301) of surface
//    energy w, applied while the spheres overlap: a deliberately simple cohesion model. The
//    library's narrow phase evaluates only touching pairs (overlap > 0), so a law cannot act
//    before contact: a cohesion that reaches across a gap (a liquid bridge) cannot be written
//    as a law yet.
//  - SpringRolling, a rolling law with a history of its own: a rolling spring-slider in the
//    spirit of Iwashita & Oda 1998 (J. Eng. Mech. 124:285): M += k_r w_t dt with
//    k_r = k R*^2, capped at mu_r R* |F_n|.
// Both are written once as templates on the number type T, in the vocabulary of
// granule/contact/math.hpp, so the library runs the same bodies for one contact (T = double)
// and for a batch of contacts (T = simd::Batch, simd::Pack<2>): the model runs batched.
#include <granule/granule.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

struct CohesiveHooke {
  static constexpr std::string_view name = "cohesive_hooke";
  static constexpr bool is_cohesive = true;  // read by granule::law_traits
  double stiffness = 2.0e4;                  // kn [N/m]
  double surface_energy = 0.0;               // w [J/m^2]

  struct Params {
    double zeta;  // damping ratio from e
  };
  Params make_params(const granule::MaterialPair& mp) const {
    const double l = std::log(mp.pair.restitution);
    return {-l / std::sqrt(l * l + granule::pi * granule::pi)};
  }

  template <class T>
  granule::NormalForce<T> force(const granule::ContactGeometry<T>& g, const Params& p) const {
    // the library's vocabulary by using-declarations: a using-directive would make
    // granule::sqrt(double) ambiguous with the C library's ::sqrt
    using granule::sqrt_nonneg;
    const T gamma_n = 2.0 * p.zeta * sqrt_nonneg(stiffness * g.m_eff);
    const T pull_off = 1.5 * granule::pi * surface_energy * g.r_eff;
    const T elastic = stiffness * g.overlap - pull_off;
    return {.total = elastic - gamma_n * g.normal_velocity, .elastic = elastic, .kn = stiffness,
            .kt = stiffness, .gamma_n = gamma_n, .gamma_t = gamma_n};
  }
};
static_assert(granule::NormalLaw<CohesiveHooke>, "CohesiveHooke must model granule::NormalLaw");
static_assert(granule::law_traits<CohesiveHooke>::is_cohesive);

// Per contact, with w_t = w_rel - (w_rel.n) n the rolling part of the relative angular velocity:
//   M += k_r w_t dt          (not in the set-up force pass: ContactGeometry::update_history)
//   if |M| > mu_r R* |F_n|:  M *= mu_r R* |F_n| / |M|     (the slider)
//   torque on i = -M, on j = +M (Contact applies the sign for j).
// The state M is a template on T (State<T>) of Vec3T<T>: stored as State<double>, held for a
// batch of contacts as State<simd::Batch>. The cap is tested on squares and applied by one
// rsqrt, with select() in place of an `if` on T values.
struct SpringRolling {
  static constexpr std::string_view name = "spring_rolling";
  double stiffness = 2.0e4;  // k [N/m]: k_r = k R*^2 [N m/rad]

  struct Params {
    double rolling;  // mu_r [-]
  };
  template <class T>
  struct State {
    granule::Vec3T<T> torque = granule::Vec3T<T>::Zero();  // spring torque M [N m]
  };
  using History = State<double>;
  Params make_params(const granule::MaterialPair& mp) const { return {mp.pair.rolling}; }

  template <class T>
  granule::Vec3T<T> torque(const granule::ContactGeometry<T>& g, const Params& p,
                           const granule::NormalForce<T>& fn, State<T>& h) const {
    using granule::abs, granule::rsqrt, granule::select;
    const granule::Vec3T<T>& w = g.relative_angular_velocity;
    granule::Vec3T<T>& m = h.torque;
    if (g.update_history) m += (stiffness * g.dt * g.r_eff * g.r_eff) * (w - w.dot(g.normal) * g.normal);
    const T mag2 = m.squaredNorm();
    const T cap = p.rolling * g.r_eff * abs(fn.total);
    const auto over = mag2 > cap * cap;  // then mag2 > 0
    m *= select(over, cap * rsqrt(select(over, mag2, T(1.0))), T(1.0));
    return -m;
  }
};
static_assert(granule::RollingLaw<SpringRolling>);

using Model = granule::Contact<CohesiveHooke, granule::Mindlin, SpringRolling>;
// runs batched: a compile-time requirement, with the library's sentence if a law breaks it
static_assert(granule::check_batched_model<Model>());
static_assert(granule::InterleavedContactModel<Model>);

// A glass bead of radius 1 mm over a glass floor (restitution 0.3, mu_s 0.3, mu_r as given).
struct Bead {
  // The Rayleigh-time check assumes Hertzian stiffness from Young's modulus; these laws' linear
  // springs (contact period 2 pi sqrt(m/kn) = 0.14 ms) are resolved by dt = 1 us, so silence it.
  granule::Simulation<Model, granule::VelocityVerlet, granule::VerletList<granule::CellGrid>> sim;
  granule::ParticleId p;
  Bead(const Model& model, double rolling, const granule::Vec3& x, const granule::Vec3& v, const granule::Vec3& w)
      : sim({.dt = 1e-6, .gravity = {0, 0, -9.81}, .timestep_warning = false}, model) {
    const granule::MaterialId glass = sim.add_material({.young = 63e9, .poisson = 0.2, .density = 2500});
    sim.set_pair(glass, glass, {.restitution = 0.3, .sliding = 0.3, .rolling = rolling});
    sim.add_wall(granule::Plane{{0, 0, 0}, {0, 0, 1}}, glass);
    p = sim.add_particle({.position = x, .velocity = v, .angular_velocity = w, .radius = 1e-3, .material = glass});
  }
  const char* kernel() const { return sim.kernel_in_use() == granule::KernelPolicy::simd ? "simd" : "scalar"; }
};

// Drops the bead onto the floor at 0.05 m/s and reports whether it rebounds or is caught by the
// cohesive well.
void drop(const char* label, const Model& model) {
  Bead b(model, 0.01, {0, 0, 1.0005e-3}, {0, 0, -0.05}, {0, 0, 0});
  double rebound = 0.0;  // largest upward speed while clear of the floor
  for (int k = 0; k < 5000; ++k) {
    b.sim.step();
    if (b.sim.position(b.p).z() > b.sim.radius(b.p)) rebound = std::max(rebound, b.sim.velocity(b.p).z());
  }
  const double gap = b.sim.position(b.p).z() - b.sim.radius(b.p);
  // at rest in contact the overlap is (F_c + m g) / kn
  std::printf("%-24s rebound/impact speed = %.3f; after 5 ms overlap %.3e m, speed %.1e m/s (%s kernel)\n",
              label, rebound / 0.05, -gap, b.sim.velocity(b.p).norm(), b.kernel());
}

// Rolls the bead along the floor at v = 0.02 m/s (w = v / R, no slip) under mu_r = 0.1. At the
// cap the rolling torque is mu_r R |F_n| = mu_r R m g (at rest on the floor |F_n| = m g, the
// pull-off force included in the balance), so the bead decelerates uniformly at a = 5/7 mu_r g
// (I = 2/5 m R^2 rolling without slip) and stops after v^2 / (2 a) = 7 v^2 / (10 mu_r g). The
// spring reaches the cap within mu_r m g / (k R) = 5e-7 rad of rolling.
void roll(const Model& model) {
  const double v = 0.02, r = 1e-3, mu_r = 0.1, g = 9.81, kn = model.normal.stiffness;
  const double m = 2500 * 4.0 / 3.0 * granule::pi * r * r * r;
  const double f_c = 1.5 * granule::pi * model.normal.surface_energy * r;
  Bead b(model, mu_r, {0, 0, r - (m * g + f_c) / kn}, {v, 0, 0}, {0, v / r, 0});  // at rest in z
  while (b.sim.velocity(b.p).x() > 0 && b.sim.steps() < 100000) b.sim.step();
  const double a = 5.0 / 7.0 * mu_r * g;
  std::printf("%-24s stops after %.3f mm in %.2f ms (uniform deceleration 5/7 mu_r g: %.3f mm in %.2f ms) "
              "(%s kernel)\n",
              "rolling, mu_r = 0.1:", 1e3 * b.sim.position(b.p).x(), 1e3 * b.sim.time(), 1e3 * v * v / (2 * a),
              1e3 * v / a, b.kernel());
}

int main() {
  drop("linear, no cohesion:", Model{});
  // With w = 5 J/m^2 the pull-off force (24 mN on R* = 1 mm) makes a well of depth
  // F_c^2 / (2 kn) = 1.4e-8 J, about the impact energy (1.3e-8 J); the damping of the first
  // half-oscillation then leaves too little energy to climb out: the bead sticks to the floor.
  const Model cohesive{{.surface_energy = 5.0}};
  drop("linear, w = 5 J/m^2:", cohesive);
  roll(cohesive);
}
