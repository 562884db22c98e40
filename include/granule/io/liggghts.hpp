// SPDX-License-Identifier: MIT
#pragma once
// LIGGGHTS (LAMMPS) files: data files and `dump custom` text dumps, read into plain structs, added
// to a Simulation, and written from one, so LIGGGHTS users can start granule from their files and
// open granule's output with their tools (LIGGGHTS' post tools, OVITO, ParaView's LIGGGHTS reader).
//
//   read_data(path)          a `read_data` file of atom_style sphere/granular: header (first line
//                            a title; `N atoms`, `M atom types`, `xlo xhi`, `ylo yhi`, `zlo zhi`,
//                            `xy xz yz`), then the sections `Atoms` (atom-ID atom-type diameter
//                            density x y z [nx ny nz]), `Velocities` (atom-ID vx vy vz wx wy wz),
//                            `Masses` and `Pair Coeffs`/`PairIJ Coeffs` (skipped); '#' comments and
//                            blank lines as read_data allows (LIGGGHTS doc/read_data.txt).
//   DumpReader, read_dump    `dump custom` text files, one or many snapshots (ITEM: TIMESTEP,
//                            NUMBER OF ATOMS, BOX BOUNDS [xy xz yz] [boundary flags], ATOMS <names>;
//                            also TIME, UNITS, LABEL). Columns by name, in any order: id, type,
//                            x y z (or xu yu zu, or the scaled xs ys zs / xsu ysu zsu, converted
//                            with the box, triclinic too), radius or diameter, and when present
//                            vx vy vz, omegax omegay omegaz, fx fy fz, tqx tqy tqz, ix iy iz,
//                            density, mass; other columns are skipped (LIGGGHTS doc/dump.txt,
//                            doc/Section_howto.txt on triclinic boxes for their bounding box).
//   add_particles(sim, ...)  adds what was read to a Simulation with a map from LIGGGHTS atom type
//                            to MaterialId; returns LIGGGHTS id -> ParticleId (IdPair, in file
//                            order). Mass comes from the material: a per-atom density (data file;
//                            a dump's density or mass column) that differs from the material's is
//                            an error. domain_of(box) gives the file's box as a Domain.
//   write_dump, DumpWriter   `dump custom` from a Simulation (snapshot_of: id type x y z vx vy vz
//                            fx fy fz omegax omegay omegaz radius, sorted by id, ITEM: TIMESTEP =
//                            steps()); one snapshot per file, or several in one (DumpWriter).
//   write_data               a data file LIGGGHTS' read_data accepts (data_of; atom_style
//                            granular/sphere: Atoms id type diameter density x y z, Velocities id
//                            vx vy vz wx wy wz). dump_text / data_text give the same as a string.
// Numbers are written in the shortest form that reads back to the same double (std::to_chars),
// so a written file reads back exactly. The box written is the Simulation's domain where it is
// finite, else the extent of the spheres (centre -+ radius); boundary flags `ff ff ff`. Atom ids
// are the ParticleId + 1 and types the material index + 1 unless WriteOptions maps them. Image
// flags are read and kept (Atom::image), not applied: granule has no periodic boundaries.
// Every error is an InputError (field "liggghts dump" or "liggghts data", value the file name)
// whose message names the line: a malformed or non-finite number, a missing column, a count
// that disagrees with `ITEM: NUMBER OF ATOMS` or `N atoms`, a negative radius, a duplicate id, an
// atom type without a material, a density that is not the material's. Hostile input is bounded
// (ReadLimits: atom count, line length; memory grows with the lines actually read). Files are
// written atomically with checked writes (io/output_file.hpp). SI units throughout (`units si`).
#include <granule/core/error.hpp>
#include <granule/core/particles.hpp>
#include <granule/core/types.hpp>
#include <granule/io/output_file.hpp>
#include <granule/sim/config.hpp>
#include <granule/version.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <exception>
#include <fstream>
#include <istream>
#include <limits>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

namespace granule::io::liggghts {

/// The simulation box. Orthogonal: [lo, hi]. Triclinic (tilt xy xz yz): the parallelepiped with
/// origin lo and edges (hi.x-lo.x, 0, 0), (xy, hi.y-lo.y, 0), (xz, yz, hi.z-lo.z); a dump stores
/// its bounding box (bound_lo/bound_hi), which the reader converts back.
struct Box {
  Vec3 lo = Vec3::Constant(-0.5);  ///< xlo ylo zlo [m] (read_data's defaults)
  Vec3 hi = Vec3::Constant(0.5);   ///< xhi yhi zhi [m]
  Vec3 tilt = Vec3::Zero();        ///< xy xz yz [m]
  bool triclinic = false;
  /// A dump's boundary flags per axis ("pp", "ff", "fs", ...); empty when the file gives none.
  std::array<std::string, 3> boundary{};

  Vec3 bound_lo() const {
    if (!triclinic) return lo;
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    return {lo[0] + std::min({0.0, xy, xz, xy + xz}), lo[1] + std::min(0.0, yz), lo[2]};
  }
  Vec3 bound_hi() const {
    if (!triclinic) return hi;
    const double xy = tilt[0], xz = tilt[1], yz = tilt[2];
    return {hi[0] + std::max({0.0, xy, xz, xy + xz}), hi[1] + std::max(0.0, yz), hi[2]};
  }
  /// Box coordinates from scaled ones (each 0..1 inside the box).
  Vec3 unscale(const Vec3& s) const {
    const Vec3 l = hi - lo;
    return {lo[0] + s[0] * l[0] + s[1] * tilt[0] + s[2] * tilt[1],
            lo[1] + s[1] * l[1] + s[2] * tilt[2], lo[2] + s[2] * l[2]};
  }
};

/// The box as a granule Domain (a triclinic box: its bounding box), for Simulation::set_domain.
inline Domain domain_of(const Box& b) { return {b.bound_lo(), b.bound_hi()}; }

/// One atom as read (or to be written). What the file does not give stays at the defaults.
struct Atom {
  std::int64_t id = 0;
  int type = 1;
  Vec3 position = Vec3::Zero();          ///< [m]
  Vec3 velocity = Vec3::Zero();          ///< [m/s]
  Vec3 angular_velocity = Vec3::Zero();  ///< [rad/s]
  Vec3 force = Vec3::Zero();             ///< [N] (dumps' fx fy fz; a Simulation computes its own)
  Vec3 torque = Vec3::Zero();            ///< [N m] (dumps' tqx tqy tqz)
  double radius = 0.0;                   ///< [m]
  double density = std::numeric_limits<double>::quiet_NaN();  ///< [kg/m^3]; NaN: not in the file
  double mass = std::numeric_limits<double>::quiet_NaN();     ///< [kg]; NaN: not in the file
  std::array<int, 3> image{0, 0, 0};    ///< periodic image flags (data nx ny nz, dump ix iy iz)
  std::size_t line = 0;                  ///< the line it was read from (1-based; 0: not read)
};

/// One snapshot of a `dump custom` file.
struct Snapshot {
  std::string source;       ///< the file name (error messages)
  std::size_t line = 0;     ///< the snapshot's first line
  std::int64_t timestep = 0;
  double time = std::numeric_limits<double>::quiet_NaN();  ///< ITEM: TIME, when present [s]
  Box box;
  std::vector<std::string> columns;  ///< the names after ITEM: ATOMS, in file order
  std::vector<Atom> atoms;           ///< in file order
  bool has_type = false, has_velocity = false, has_angular_velocity = false, has_force = false,
       has_torque = false, has_image = false, has_density = false, has_mass = false;
};

/// A LIGGGHTS/LAMMPS data file of atom_style sphere (granular).
struct DataFile {
  std::string source;  ///< the file name (error messages)
  std::string title;   ///< the first line
  Box box;
  int atom_types = 0;
  std::vector<Atom> atoms;        ///< in file order; density and image flags set
  bool has_velocities = false;    ///< a Velocities section was read
  bool has_image = false;         ///< the atom lines carry nx ny nz
};

/// Bounds against hostile input (the memory used grows with the lines actually present).
struct ReadLimits {
  std::uint64_t max_atoms = 1'000'000'000;  ///< larger counts in a header are refused
  std::size_t max_line = 1 << 20;           ///< longer lines are refused [characters]
  int max_atom_types = 1'000'000;
};

/// LIGGGHTS atom type -> granule material.
using TypeMap = std::map<int, MaterialId>;

/// The particle a LIGGGHTS atom became.
struct IdPair {
  std::int64_t liggghts = 0;
  ParticleId particle{};
};

struct AddOptions {
  /// Largest relative difference between a file's per-atom density and the material's density.
  /// LIGGGHTS' dumps print 6 significant digits (%g): 1e-5 admits their rounding and still
  /// catches a wrong material.
  double density_tolerance = 1e-5;
  bool velocities = true;          ///< take the file's velocities (else zero)
  bool angular_velocities = true;  ///< take the file's angular velocities (else zero)
};

struct WriteOptions {
  /// granule material -> LIGGGHTS atom type; empty: the material's index + 1. A particle whose
  /// material the map lacks is an error.
  std::map<MaterialId, int> types{};
  /// granule particle -> LIGGGHTS id (e.g. what add_particles returned); empty: the ParticleId
  /// + 1 (LIGGGHTS ids are positive). A particle the map lacks is an error.
  std::span<const IdPair> ids{};
};

namespace detail {

inline constexpr const char* dump_field = "liggghts dump";
inline constexpr const char* data_field = "liggghts data";

[[noreturn]] inline void fail(const char* field, const std::string& source, std::size_t line,
                              const std::string& why) {
  throw InputError(field, source, line != 0 ? "line " + std::to_string(line) + ": " + why : why);
}

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// The whitespace-separated words of `s` (views into it).
inline void split(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    const std::size_t b = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
}

/// A word shown in a message: at most 40 characters, control characters replaced.
inline std::string shown(std::string_view w) {
  std::string s(w.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) == 127) c = '?';
  if (w.size() > 40) s += "...";
  return "'" + s + "'";
}

/// A number as strtod reads it (an optional '+' too), the whole word. 0: parsed; 1: not a
/// number; 2: beyond the range of a double (|v| > 1.8e308 or < 4.9e-324).
inline int to_double(std::string_view w, double& v) {
  if (!w.empty() && w.front() == '+') w.remove_prefix(1);  // from_chars takes '-' only
  if (w.empty() || w.front() == '+') return 1;
  const char* end = w.data() + w.size();
  const auto r = std::from_chars(w.data(), end, v, std::chars_format::general);
  if (r.ptr != end || r.ec == std::errc::invalid_argument) return 1;
  return r.ec == std::errc() ? 0 : 2;
}

/// 0: parsed; 1: not an integer; 2: out of range.
template <class Int>
int to_int(std::string_view w, Int& v) {
  if (!w.empty() && w.front() == '+') w.remove_prefix(1);
  if (w.empty() || w.front() == '+') return 1;
  const char* end = w.data() + w.size();
  const auto r = std::from_chars(w.data(), end, v);
  if (r.ptr != end || r.ec == std::errc::invalid_argument) return 1;
  return r.ec == std::errc() ? 0 : 2;
}

/// Reads lines (without the '\n' and a trailing '\r') from a stream, counting them, refusing
/// lines longer than the limit before they are stored.
class LineReader {
 public:
  LineReader(std::istream& in, const char* field, std::string source, std::size_t max_line)
      : buf_(in.rdbuf()), field_(field), source_(std::move(source)), max_line_(max_line) {}

  bool next(std::string& line) {
    line.clear();
    if (!buf_) return false;
    using traits = std::char_traits<char>;
    int c = buf_->sbumpc();
    if (c == traits::eof()) return false;
    ++line_;
    while (c != traits::eof() && c != '\n') {
      if (line.size() >= max_line_)
        fail(field_, source_, line_, "longer than " + std::to_string(max_line_) + " characters");
      line.push_back(static_cast<char>(c));
      c = buf_->sbumpc();
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  std::size_t line() const { return line_; }
  const std::string& source() const { return source_; }
  const char* field() const { return field_; }
  [[noreturn]] void error(const std::string& why) const { fail(field_, source_, line_, why); }
  [[noreturn]] void error_at(std::size_t line, const std::string& why) const {
    fail(field_, source_, line, why);
  }

 private:
  std::streambuf* buf_;
  const char* field_;
  std::string source_;
  std::size_t max_line_;
  std::size_t line_ = 0;
};

inline double number(const LineReader& r, std::string_view w, std::string_view what) {
  double v = 0.0;
  const int e = to_double(w, v);
  if (e == 1) r.error(std::string(what) + ": " + shown(w) + " is not a number");
  if (e == 2) r.error(std::string(what) + ": " + shown(w) + " is out of range");
  if (!std::isfinite(v)) r.error(std::string(what) + ": " + shown(w) + " is not finite");
  return v;
}

template <class Int>
Int integer(const LineReader& r, std::string_view w, std::string_view what) {
  Int v{};
  const int e = to_int(w, v);
  if (e == 1) r.error(std::string(what) + ": " + shown(w) + " is not an integer");
  if (e == 2) r.error(std::string(what) + ": " + shown(w) + " is out of range");
  return v;
}

inline std::string_view strip_comment(std::string_view s) {
  const auto h = s.find('#');
  return h == std::string_view::npos ? s : s.substr(0, h);
}

/// Refuses duplicate atom ids (the map to ParticleIds needs them unique).
inline void check_unique_ids(const std::vector<Atom>& atoms, const char* field,
                             const std::string& source) {
  std::vector<std::pair<std::int64_t, std::size_t>> ids;
  ids.reserve(atoms.size());
  for (const Atom& a : atoms) ids.emplace_back(a.id, a.line);
  std::sort(ids.begin(), ids.end());
  for (std::size_t k = 1; k < ids.size(); ++k)
    if (ids[k].first == ids[k - 1].first)
      fail(field, source, std::max(ids[k].second, ids[k - 1].second),
           "atom id " + std::to_string(ids[k].first) + " appears twice (also on line " +
               std::to_string(std::min(ids[k].second, ids[k - 1].second)) + ")");
}

/// Where a dump's columns are (-1: absent).
struct DumpColumns {
  int id = -1, type = -1, radius = -1, diameter = -1, density = -1, mass = -1;
  std::array<int, 3> pos{-1, -1, -1}, vel{-1, -1, -1}, omega{-1, -1, -1}, force{-1, -1, -1},
      torque{-1, -1, -1}, image{-1, -1, -1};
  bool scaled = false;
  std::size_t count = 0;
};

inline DumpColumns dump_columns(const LineReader& r, const std::vector<std::string>& names) {
  DumpColumns c;
  c.count = names.size();
  std::map<std::string_view, int> at;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (!at.emplace(names[k], static_cast<int>(k)).second)
      r.error("ITEM: ATOMS names column " + shown(names[k]) + " twice");
  auto get = [&](std::string_view n) {
    const auto it = at.find(n);
    return it == at.end() ? -1 : it->second;
  };
  auto triple = [&](const char* a, const char* b, const char* d, std::array<int, 3>& out,
                    bool required) {
    out = {get(a), get(b), get(d)};
    const int present = (out[0] >= 0) + (out[1] >= 0) + (out[2] >= 0);
    if (present == 0 && !required) return false;
    if (present != 3) {
      if (present == 0) return false;
      r.error(std::string("ITEM: ATOMS has some of the columns ") + a + " " + b + " " + d +
              " but not all three");
    }
    return true;
  };
  c.id = get("id");
  if (c.id < 0) r.error("ITEM: ATOMS has no column 'id'");
  c.type = get("type");
  static constexpr const char* kinds[4][3] = {
      {"x", "y", "z"}, {"xu", "yu", "zu"}, {"xs", "ys", "zs"}, {"xsu", "ysu", "zsu"}};
  bool found = false;
  for (int k = 0; k < 4 && !found; ++k)
    if (triple(kinds[k][0], kinds[k][1], kinds[k][2], c.pos, false)) {
      found = true;
      c.scaled = k >= 2;
    }
  if (!found)
    r.error("ITEM: ATOMS has no positions: it needs the columns x y z (or xu yu zu, xs ys zs, "
            "xsu ysu zsu)");
  c.radius = get("radius");
  c.diameter = get("diameter");
  if (c.radius < 0 && c.diameter < 0) r.error("ITEM: ATOMS has no column 'radius' (or 'diameter')");
  c.density = get("density");
  c.mass = get("mass");
  triple("vx", "vy", "vz", c.vel, false);
  triple("omegax", "omegay", "omegaz", c.omega, false);
  triple("fx", "fy", "fz", c.force, false);
  triple("tqx", "tqy", "tqz", c.torque, false);
  triple("ix", "iy", "iz", c.image, false);
  return c;
}

inline bool is_item(std::string_view line, std::string_view& rest) {
  const std::string_view t = trim(line);
  if (t.substr(0, 5) != "ITEM:") return false;
  rest = trim(t.substr(5));
  return true;
}

inline bool starts_with_word(std::string_view s, std::string_view w, std::string_view& rest) {
  if (s.substr(0, w.size()) != w) return false;
  if (s.size() > w.size() && !is_space(s[w.size()])) return false;
  rest = trim(s.substr(w.size()));
  return true;
}

/// Text output in chunks to a file (a dump of many particles is not held in memory at once), or
/// into a string.
class TextSink {
 public:
  explicit TextSink(OutputFile& f) : f_(&f) { buf_.reserve(chunk + 256); }
  explicit TextSink(std::string& s) : s_(&s) {}
  TextSink(const TextSink&) = delete;
  TextSink& operator=(const TextSink&) = delete;
  void add(std::string_view s) {
    buf_.append(s);
    if (buf_.size() >= chunk) flush();
  }
  void add(char c) { buf_.push_back(c); }
  /// The shortest text that reads back as the same double.
  void number(double v) {
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }
  template <class Int>
    requires std::is_integral_v<Int>
  void integer(Int v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, r.ptr);
  }
  void vec(const Vec3& v) {
    for (int k = 0; k < 3; ++k) {
      add(' ');
      number(v[k]);
    }
  }
  void end_line() {
    buf_.push_back('\n');
    if (buf_.size() >= chunk) flush();
  }
  void flush() {
    if (f_) f_->write(buf_);
    else s_->append(buf_);
    buf_.clear();
  }

 private:
  static constexpr std::size_t chunk = 1 << 16;
  OutputFile* f_ = nullptr;
  std::string* s_ = nullptr;
  std::string buf_;
};

inline void write_snapshot(TextSink& out, const Snapshot& s) {
  out.add("ITEM: TIMESTEP\n");
  out.integer(s.timestep);
  out.add("\nITEM: NUMBER OF ATOMS\n");
  out.integer(s.atoms.size());
  out.add(s.box.triclinic ? "\nITEM: BOX BOUNDS xy xz yz" : "\nITEM: BOX BOUNDS");
  for (int k = 0; k < 3; ++k) {
    const std::string& b = s.box.boundary[static_cast<std::size_t>(k)];
    out.add(' ');
    out.add(b.empty() ? std::string_view("ff") : std::string_view(b));
  }
  out.end_line();
  const Vec3 lo = s.box.bound_lo(), hi = s.box.bound_hi();
  for (int k = 0; k < 3; ++k) {
    out.number(lo[k]);
    out.add(' ');
    out.number(hi[k]);
    if (s.box.triclinic) {
      out.add(' ');
      out.number(s.box.tilt[k]);
    }
    out.end_line();
  }
  out.add("ITEM: ATOMS id type x y z");
  if (s.has_velocity) out.add(" vx vy vz");
  if (s.has_force) out.add(" fx fy fz");
  if (s.has_angular_velocity) out.add(" omegax omegay omegaz");
  out.add(" radius");
  if (s.has_density) out.add(" density");
  out.end_line();
  for (const Atom& a : s.atoms) {
    out.integer(a.id);
    out.add(' ');
    out.integer(a.type);
    out.vec(a.position);
    if (s.has_velocity) out.vec(a.velocity);
    if (s.has_force) out.vec(a.force);
    if (s.has_angular_velocity) out.vec(a.angular_velocity);
    out.add(' ');
    out.number(a.radius);
    if (s.has_density) {
      out.add(' ');
      out.number(a.density);
    }
    out.end_line();
  }
}

/// The box of a Simulation's output: its domain where finite, else the spheres' extent.
inline Box output_box(const ParticleStore& ps, const Domain& d) {
  Box b;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 x = ps.position.get(i);
    const double r = ps.radius[i];
    lo = lo.cwiseMin(x - Vec3::Constant(r));
    hi = hi.cwiseMax(x + Vec3::Constant(r));
  }
  for (int k = 0; k < 3; ++k) {
    if (std::isfinite(d.lo[k])) lo[k] = d.lo[k];
    if (std::isfinite(d.hi[k])) hi[k] = d.hi[k];
    if (!(std::isfinite(lo[k]) && std::isfinite(hi[k]) && lo[k] < hi[k])) {
      // no particles (or one degenerate extent): LAMMPS' default box around what there is
      const double c = std::isfinite(lo[k]) ? lo[k] : std::isfinite(hi[k]) ? hi[k] : 0.0;
      lo[k] = c - 0.5;
      hi[k] = c + 0.5;
    }
  }
  b.lo = lo;
  b.hi = hi;
  b.boundary = {"ff", "ff", "ff"};
  return b;
}

/// The atoms of a Simulation's particles, sorted by LIGGGHTS id.
template <class Sim>
std::vector<Atom> atoms_of(const Sim& sim, const WriteOptions& opt, bool with_density) {
  const ParticleStore& ps = sim.particles();
  std::unordered_map<std::uint64_t, std::int64_t> ids;
  for (const IdPair& p : opt.ids) ids[to_underlying(p.particle)] = p.liggghts;
  std::vector<Atom> atoms(ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    Atom& a = atoms[i];
    const std::uint64_t pid = ps.id[i];
    if (opt.ids.empty()) {
      a.id = static_cast<std::int64_t>(pid + 1);
    } else {
      const auto it = ids.find(pid);
      if (it == ids.end())
        throw InputError("ids", std::to_string(pid),
                         "particle " + std::to_string(pid) + " has no LIGGGHTS id in WriteOptions::ids");
      a.id = it->second;
    }
    const MaterialId m{ps.material[i]};
    if (opt.types.empty()) {
      a.type = static_cast<int>(ps.material[i]) + 1;
    } else {
      const auto it = opt.types.find(m);
      if (it == opt.types.end())
        throw InputError("types", std::to_string(ps.material[i]),
                         "material " + std::to_string(ps.material[i]) +
                             " has no LIGGGHTS atom type in WriteOptions::types");
      a.type = it->second;
    }
    a.position = ps.position.get(i);
    a.velocity = ps.velocity.get(i);
    a.angular_velocity = ps.angular_velocity.get(i);
    a.force = ps.force.get(i);
    a.torque = ps.torque.get(i);
    a.radius = ps.radius[i];
    a.mass = ps.mass[i];
    if (with_density) a.density = sim.materials().material(m).density;
  }
  std::sort(atoms.begin(), atoms.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
  for (std::size_t k = 1; k < atoms.size(); ++k)
    if (atoms[k].id == atoms[k - 1].id)
      throw InputError("ids", std::to_string(atoms[k].id),
                       "two particles have the same LIGGGHTS id in WriteOptions::ids");
  return atoms;
}

}  // namespace detail

// ---- dumps ----------------------------------------------------------------------------------

/// Reads the snapshots of a `dump custom` text file one after the other.
class DumpReader {
 public:
  /// Opens `path`; throws InputError naming it when it cannot be read.
  explicit DumpReader(const std::string& path, ReadLimits limits = {})
      : file_(std::make_unique<std::ifstream>(path, std::ios::binary)),
        lines_(*file_, detail::dump_field, path, limits.max_line),
        limits_(limits) {
    if (!*file_) throw InputError(detail::dump_field, path, "cannot open the file for reading");
  }
  /// Reads from a stream; `source` names it in messages.
  DumpReader(std::istream& in, std::string source, ReadLimits limits = {})
      : lines_(in, detail::dump_field, std::move(source), limits.max_line), limits_(limits) {}

  /// Reads the next snapshot into `s`; false at the end of the file.
  bool next(Snapshot& s) { return read(&s); }
  /// Reads the next snapshot's headers and steps over its atom lines (their count and number of
  /// values checked, not their numbers); false at the end of the file.
  bool skip() { return read(nullptr); }
  /// Snapshots read or skipped so far.
  std::size_t count() const { return count_; }
  const std::string& source() const { return lines_.source(); }

 private:
  /// The next non-blank line (or the one kept back); false at the end.
  bool line(std::string& out, std::size_t& no) {
    if (have_pending_) {
      have_pending_ = false;
      out.swap(pending_);
      no = pending_line_;
      return true;
    }
    while (lines_.next(out))
      if (!detail::trim(out).empty()) {
        no = lines_.line();
        return true;
      }
    return false;
  }
  void unread(std::string& l, std::size_t no) {
    pending_.swap(l);
    pending_line_ = no;
    have_pending_ = true;
  }
  /// The value line after an ITEM line, split into words (exactly `n` of them).
  void value_line(std::string_view item, std::size_t n, std::vector<std::string_view>& words,
                  std::string& l) {
    std::size_t no = 0;
    std::string_view rest;
    if (!line(l, no) || detail::is_item(l, rest))
      lines_.error("ITEM: " + std::string(item) + " is not followed by its value");
    detail::split(l, words);
    if (words.size() != n)
      lines_.error("ITEM: " + std::string(item) + " needs " + std::to_string(n) + " value" +
                   (n > 1 ? "s" : "") + ", found " + std::to_string(words.size()));
  }

  bool read(Snapshot* s) {
    std::string l, v;
    std::size_t no = 0;
    if (!line(l, no)) return false;
    Snapshot tmp;
    Snapshot& snap = s ? *s : tmp;
    snap = Snapshot{};
    snap.source = lines_.source();
    snap.line = no;
    bool have_n = false, have_box = false, have_step = false, have_time = false;
    std::uint64_t n = 0;
    std::vector<std::string_view> words;
    auto once = [&](bool& seen, std::string_view item) {
      if (seen) lines_.error_at(no, "a second ITEM: " + std::string(item) + " before ITEM: ATOMS");
      seen = true;
    };
    for (;;) {
      std::string_view item, rest;
      if (!detail::is_item(l, item))
        lines_.error_at(no, "expected an 'ITEM:' line, found " + detail::shown(detail::trim(l)));
      if (item == "TIMESTEP") {
        once(have_step, item);
        value_line(item, 1, words, v);
        snap.timestep = detail::integer<std::int64_t>(lines_, words[0], "timestep");
      } else if (item == "TIME") {
        once(have_time, item);
        value_line(item, 1, words, v);
        snap.time = detail::number(lines_, words[0], "time");
      } else if (item == "UNITS" || item == "LABEL") {
        std::size_t vno = 0;
        if (!line(v, vno) || detail::is_item(v, rest))
          lines_.error("ITEM: " + std::string(item) + " is not followed by its value");
      } else if (item == "NUMBER OF ATOMS") {
        once(have_n, item);
        value_line(item, 1, words, v);
        n = detail::integer<std::uint64_t>(lines_, words[0], "number of atoms");
        if (n > limits_.max_atoms)
          lines_.error("ITEM: NUMBER OF ATOMS " + std::to_string(n) + " exceeds the limit of " +
                       std::to_string(limits_.max_atoms) + " (ReadLimits::max_atoms)");
      } else if (detail::starts_with_word(item, "BOX BOUNDS", rest)) {
        once(have_box, "BOX BOUNDS");
        read_box(rest, snap.box);
      } else if (detail::starts_with_word(item, "ATOMS", rest)) {
        if (!have_n) lines_.error_at(no, "ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
        if (!have_box) lines_.error_at(no, "ITEM: ATOMS before ITEM: BOX BOUNDS");
        detail::split(rest, words);
        snap.columns.assign(words.begin(), words.end());
        read_atoms(no, n, s != nullptr, snap);
        ++count_;
        return true;
      } else {
        lines_.error_at(no, "unknown item " + detail::shown(item) +
                                " (a dump custom snapshot has TIMESTEP, NUMBER OF ATOMS, BOX "
                                "BOUNDS and ATOMS)");
      }
      if (!line(l, no)) lines_.error("the file ends before the snapshot's ITEM: ATOMS");
    }
  }

  void read_box(std::string_view flags, Box& box) {
    std::vector<std::string_view> w;
    detail::split(flags, w);
    std::size_t k0 = 0;
    if (w.size() >= 3 && w[0] == "xy" && w[1] == "xz" && w[2] == "yz") {
      box.triclinic = true;
      k0 = 3;
    }
    if (w.size() != k0 && w.size() != k0 + 3)
      lines_.error("ITEM: BOX BOUNDS takes [xy xz yz] and three boundary flags, found " +
                   detail::shown(flags));
    for (std::size_t k = k0; k < w.size(); ++k) {
      const std::string_view f = w[k], letters = "pfsm";
      if (f.size() != 2 || letters.find(f[0]) == letters.npos || letters.find(f[1]) == letters.npos)
        lines_.error("ITEM: BOX BOUNDS: boundary flag " + detail::shown(f) +
                     " is not two of p, f, s, m");
      box.boundary[k - k0] = std::string(f);
    }
    Vec3 lo, hi;
    std::string l;
    static constexpr const char* axis[3] = {"x", "y", "z"};
    static constexpr const char* tilt[3] = {"xy", "xz", "yz"};
    for (int k = 0; k < 3; ++k) {
      std::size_t no = 0;
      std::string_view rest;
      if (!line(l, no) || detail::is_item(l, rest))
        lines_.error("ITEM: BOX BOUNDS needs three lines of bounds");
      detail::split(l, w);
      const std::size_t need = box.triclinic ? 3 : 2;
      if (w.size() != need)
        lines_.error("ITEM: BOX BOUNDS: a line of " + std::to_string(need) + " numbers expected, " +
                     std::to_string(w.size()) + " found");
      lo[k] = detail::number(lines_, w[0], std::string(axis[k]) + "lo");
      hi[k] = detail::number(lines_, w[1], std::string(axis[k]) + "hi");
      if (box.triclinic) box.tilt[k] = detail::number(lines_, w[2], tilt[k]);
      if (!(lo[k] <= hi[k]))
        lines_.error(std::string("ITEM: BOX BOUNDS: ") + axis[k] + "lo > " + axis[k] + "hi");
    }
    if (box.triclinic) {  // the file holds the bounding box; the box itself is inside it
      const double xy = box.tilt[0], xz = box.tilt[1], yz = box.tilt[2];
      lo[0] -= std::min({0.0, xy, xz, xy + xz});
      hi[0] -= std::max({0.0, xy, xz, xy + xz});
      lo[1] -= std::min(0.0, yz);
      hi[1] -= std::max(0.0, yz);
    }
    box.lo = lo;
    box.hi = hi;
  }

  void read_atoms(std::size_t item_line, std::uint64_t n, bool parse, Snapshot& snap) {
    const detail::DumpColumns c = detail::dump_columns(lines_, snap.columns);
    snap.has_type = c.type >= 0;
    snap.has_velocity = c.vel[0] >= 0;
    snap.has_angular_velocity = c.omega[0] >= 0;
    snap.has_force = c.force[0] >= 0;
    snap.has_torque = c.torque[0] >= 0;
    snap.has_image = c.image[0] >= 0;
    snap.has_density = c.density >= 0;
    snap.has_mass = c.mass >= 0;
    if (parse) snap.atoms.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(n, 1u << 12)));
    std::string l;
    std::size_t no = 0;
    std::vector<std::string_view> w;
    for (std::uint64_t k = 0; k < n; ++k) {
      std::string_view rest;
      const bool got = line(l, no);
      if (!got || detail::is_item(l, rest)) {
        const std::string why = "ITEM: NUMBER OF ATOMS says " + std::to_string(n) +
                                ", but the ITEM: ATOMS section (line " + std::to_string(item_line) +
                                ") holds " + std::to_string(k) + " atom lines";
        if (got) lines_.error_at(no, why);
        lines_.error(why);
      }
      detail::split(l, w);
      if (w.size() != c.count)
        lines_.error_at(no, std::to_string(w.size()) + " values, but ITEM: ATOMS names " +
                                std::to_string(c.count) + " columns");
      if (parse) snap.atoms.push_back(atom(c, w, no, snap));
    }
    // a further line that is not an ITEM: more atoms than announced
    std::string_view rest;
    if (line(l, no)) {
      if (!detail::is_item(l, rest))
        lines_.error_at(no, "more atom lines than ITEM: NUMBER OF ATOMS says (" + std::to_string(n) +
                                "; ITEM: ATOMS on line " + std::to_string(item_line) + ")");
      unread(l, no);
    }
    if (parse) detail::check_unique_ids(snap.atoms, detail::dump_field, snap.source);
  }

  Atom atom(const detail::DumpColumns& c, const std::vector<std::string_view>& w, std::size_t no,
            const Snapshot& snap) const {
    Atom a;
    a.line = no;
    const auto word = [&](int col) { return w[static_cast<std::size_t>(col)]; };
    const auto num = [&](int col) {
      return detail::number(lines_, word(col), "column '" + snap.columns[static_cast<std::size_t>(col)] + "'");
    };
    const auto vec = [&](const std::array<int, 3>& cols) {
      return Vec3(num(cols[0]), num(cols[1]), num(cols[2]));
    };
    a.id = detail::integer<std::int64_t>(lines_, word(c.id), "column 'id'");
    if (c.type >= 0) {
      a.type = detail::integer<int>(lines_, word(c.type), "column 'type'");
      if (a.type < 1) lines_.error("column 'type': atom types start at 1, found " + detail::shown(word(c.type)));
    }
    a.position = vec(c.pos);
    if (c.scaled) a.position = snap.box.unscale(a.position);
    if (c.radius >= 0) {
      a.radius = num(c.radius);
      if (a.radius < 0) lines_.error("column 'radius': " + detail::shown(word(c.radius)) + " is negative");
    } else {
      const double d = num(c.diameter);
      if (d < 0) lines_.error("column 'diameter': " + detail::shown(word(c.diameter)) + " is negative");
      a.radius = 0.5 * d;
    }
    if (c.vel[0] >= 0) a.velocity = vec(c.vel);
    if (c.omega[0] >= 0) a.angular_velocity = vec(c.omega);
    if (c.force[0] >= 0) a.force = vec(c.force);
    if (c.torque[0] >= 0) a.torque = vec(c.torque);
    if (c.image[0] >= 0)
      for (std::size_t k = 0; k < 3; ++k)
        a.image[k] = detail::integer<int>(lines_, word(c.image[k]), "image flag");
    if (c.density >= 0) {
      a.density = num(c.density);
      if (!(a.density > 0)) lines_.error("column 'density': " + detail::shown(word(c.density)) + " is not > 0");
    }
    if (c.mass >= 0) {
      a.mass = num(c.mass);
      if (!(a.mass > 0)) lines_.error("column 'mass': " + detail::shown(word(c.mass)) + " is not > 0");
    }
    return a;
  }

  std::unique_ptr<std::ifstream> file_;
  detail::LineReader lines_;
  ReadLimits limits_;
  std::string pending_;
  std::size_t pending_line_ = 0;
  bool have_pending_ = false;
  std::size_t count_ = 0;
};

/// The last snapshot of a dump file (a first pass counts the snapshots without parsing their
/// numbers). Throws InputError when the file has none.
inline Snapshot read_dump(const std::string& path, ReadLimits limits = {}) {
  std::size_t n = 0;
  {
    DumpReader r(path, limits);
    while (r.skip()) ++n;
  }
  if (n == 0) throw InputError(detail::dump_field, path, "no snapshot in the file");
  DumpReader r(path, limits);
  for (std::size_t k = 0; k + 1 < n; ++k) r.skip();
  Snapshot s;
  if (!r.next(s)) throw InputError(detail::dump_field, path, "the file changed while it was read");
  return s;
}

/// Snapshot `index` (0: the first) of a dump file. Throws InputError when it has fewer.
inline Snapshot read_dump(const std::string& path, std::size_t index, ReadLimits limits = {}) {
  DumpReader r(path, limits);
  Snapshot s;
  for (std::size_t k = 0; k <= index; ++k)
    if (!(k < index ? r.skip() : r.next(s)))
      throw InputError(detail::dump_field, path,
                       "snapshot " + std::to_string(index) + " (counted from 0) asked for, the file holds " +
                           std::to_string(k));
  return s;
}

// ---- data files -----------------------------------------------------------------------------

/// Reads a data file of atom_style sphere/granular from a stream; `source` names it in messages.
inline DataFile read_data(std::istream& in, const std::string& source, ReadLimits limits = {}) {
  using namespace detail;
  LineReader r(in, data_field, source, limits.max_line);
  DataFile d;
  d.source = source;
  std::string l;
  if (!r.next(l)) r.error("the file is empty (a data file starts with a title line)");
  d.title = std::string(trim(l));
  std::vector<std::string_view> w;
  std::uint64_t natoms = 0;
  bool have_atoms_count = false, have_types = false;
  bool have[4] = {false, false, false, false};  // xlo xhi, ylo yhi, zlo zhi, xy xz yz
  // ---- header
  std::string keyword;
  std::size_t keyword_line = 0;
  std::string hint;
  while (r.next(l)) {
    const std::string_view body = trim(strip_comment(l));
    if (body.empty()) continue;
    split(body, w);
    std::size_t nnum = 0;
    double tmp = 0;
    while (nnum < w.size() && to_double(w[nnum], tmp) != 1) ++nnum;
    if (nnum == 0) {  // the body begins
      keyword = std::string(body);
      keyword_line = r.line();
      const auto h = l.find('#');
      if (h != std::string::npos) hint = std::string(trim(std::string_view(l).substr(h + 1)));
      break;
    }
    std::string kw;
    for (std::size_t k = nnum; k < w.size(); ++k) {
      if (k > nnum) kw += ' ';
      kw.append(w[k]);
    }
    auto need = [&](std::size_t count) {
      if (nnum != count)
        r.error("header line '" + kw + "' takes " + std::to_string(count) + " value" +
                (count > 1 ? "s" : "") + ", found " + std::to_string(nnum));
    };
    auto box_line = [&](int k, const char* what) {
      need(2);
      if (have[k]) r.error(std::string("a second '") + what + "' line");
      have[k] = true;
      d.box.lo[k] = number(r, w[0], std::string(what) + " lo");
      d.box.hi[k] = number(r, w[1], std::string(what) + " hi");
      if (!(d.box.lo[k] < d.box.hi[k])) r.error(std::string("'") + what + "' needs lo < hi");
    };
    if (kw == "atoms") {
      need(1);
      if (have_atoms_count) r.error("a second 'atoms' line");
      have_atoms_count = true;
      natoms = integer<std::uint64_t>(r, w[0], "atoms");
      if (natoms > limits.max_atoms)
        r.error(std::to_string(natoms) + " atoms exceed the limit of " +
                std::to_string(limits.max_atoms) + " (ReadLimits::max_atoms)");
    } else if (kw == "atom types") {
      need(1);
      if (have_types) r.error("a second 'atom types' line");
      have_types = true;
      d.atom_types = integer<int>(r, w[0], "atom types");
      if (d.atom_types < 1 || d.atom_types > limits.max_atom_types)
        r.error("'atom types' must be 1.." + std::to_string(limits.max_atom_types) + ", found " +
                std::to_string(d.atom_types));
    } else if (kw == "xlo xhi") {
      box_line(0, "xlo xhi");
    } else if (kw == "ylo yhi") {
      box_line(1, "ylo yhi");
    } else if (kw == "zlo zhi") {
      box_line(2, "zlo zhi");
    } else if (kw == "xy xz yz") {
      need(3);
      if (have[3]) r.error("a second 'xy xz yz' line");
      have[3] = true;
      d.box.triclinic = true;
      d.box.tilt = {number(r, w[0], "xy"), number(r, w[1], "xz"), number(r, w[2], "yz")};
    } else if (kw == "bonds" || kw == "angles" || kw == "dihedrals" || kw == "impropers" ||
               kw == "ellipsoids" || kw == "lines" || kw == "triangles" || kw == "bodies") {
      need(1);
      if (integer<std::uint64_t>(r, w[0], kw) != 0)
        r.error("the file has " + std::string(w[0]) + " " + kw +
                ": granule reads atom_style sphere/granular data files (spheres, no topology)");
    } else if (kw == "bond types" || kw == "angle types" || kw == "dihedral types" ||
               kw == "improper types" || kw == "extra bond per atom" ||
               kw == "extra angle per atom" || kw == "extra dihedral per atom" ||
               kw == "extra improper per atom" || kw == "extra special per atom") {
      need(1);
      (void)integer<std::uint64_t>(r, w[0], kw);
    } else {
      r.error("unknown header line " + shown(body));
    }
  }
  if (natoms > 0 && !have_types) r.error_at(keyword_line, "the header has atoms but no 'atom types' line");
  // ---- body: sections
  auto section_lines = [&](const std::string& name, std::uint64_t count, auto&& each) {
    // LAMMPS skips the line after a section keyword; it must be blank here (else a value line
    // would be lost silently)
    if (!r.next(l)) r.error("the file ends after '" + name + "'");
    if (!trim(strip_comment(l)).empty())
      r.error("the line after '" + name + "' must be blank (read_data skips it), found " +
              shown(trim(l)));
    for (std::uint64_t k = 0; k < count; ++k) {
      if (!r.next(l))
        r.error("the file ends in the " + name + " section after " + std::to_string(k) + " of " +
                std::to_string(count) + " lines (the header says " + std::to_string(natoms) +
                " atoms, " + std::to_string(d.atom_types) + " atom types)");
      const std::string_view body = trim(strip_comment(l));
      if (body.empty())
        r.error("blank line in the " + name + " section after " + std::to_string(k) + " of " +
                std::to_string(count) + " lines (the header says " + std::to_string(natoms) +
                " atoms, " + std::to_string(d.atom_types) + " atom types)");
      split(body, w);
      each(w);
    }
  };
  std::unordered_map<std::int64_t, std::size_t> index;
  bool atoms_read = false, velocities_read = false, masses_read = false, pair_read = false;
  std::size_t atom_words = 0;
  std::vector<char> vel_set;
  while (!keyword.empty()) {
    const std::size_t at = keyword_line;
    if (keyword == "Atoms") {
      if (atoms_read) r.error_at(at, "a second Atoms section");
      atoms_read = true;
      if (!hint.empty() && hint != "sphere" && hint != "granular")
        r.error_at(at, "Atoms section of atom style '" + hint +
                           "': granule reads atom_style sphere/granular (id type diameter density x y z)");
      if (!have_atoms_count) r.error_at(at, "an Atoms section, but the header has no 'N atoms' line");
      d.atoms.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(natoms, 1u << 12)));
      index.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(natoms, 1u << 12)));
      section_lines("Atoms", natoms, [&](const std::vector<std::string_view>& v) {
        if (v.size() != 7 && v.size() != 10)
          r.error("an atom line of atom_style sphere/granular has 7 values (id type diameter "
                  "density x y z) or 10 (with nx ny nz), found " + std::to_string(v.size()));
        if (atom_words == 0) atom_words = v.size();
        if (v.size() != atom_words)
          r.error("image flags on some atom lines only (" + std::to_string(v.size()) +
                  " values here, " + std::to_string(atom_words) + " on the first)");
        Atom a;
        a.line = r.line();
        a.id = integer<std::int64_t>(r, v[0], "atom-ID");
        if (a.id < 1) r.error("atom-ID must be > 0, found " + shown(v[0]));
        a.type = integer<int>(r, v[1], "atom-type");
        if (a.type < 1 || a.type > d.atom_types)
          r.error("atom-type " + std::to_string(a.type) + " outside 1.." +
                  std::to_string(d.atom_types) + " ('atom types' in the header)");
        const double dia = number(r, v[2], "diameter");
        if (dia < 0) r.error("diameter: " + shown(v[2]) + " is negative");
        a.radius = 0.5 * dia;
        a.density = number(r, v[3], "density");
        if (!(a.density > 0)) r.error("density: " + shown(v[3]) + " must be > 0");
        a.position = {number(r, v[4], "x"), number(r, v[5], "y"), number(r, v[6], "z")};
        if (v.size() == 10)
          for (std::size_t k = 0; k < 3; ++k) a.image[k] = integer<int>(r, v[7 + k], "image flag");
        if (!index.emplace(a.id, d.atoms.size()).second)
          r.error("atom-ID " + std::to_string(a.id) + " appears twice (also on line " +
                  std::to_string(d.atoms[index[a.id]].line) + ")");
        d.atoms.push_back(a);
      });
      d.has_image = atom_words == 10;
    } else if (keyword == "Velocities") {
      if (velocities_read) r.error_at(at, "a second Velocities section");
      if (!atoms_read) r.error_at(at, "a Velocities section before the Atoms section");
      velocities_read = true;
      vel_set.assign(d.atoms.size(), 0);
      section_lines("Velocities", natoms, [&](const std::vector<std::string_view>& v) {
        if (v.size() != 7)
          r.error("a velocity line of atom_style sphere/granular has 7 values (id vx vy vz wx wy "
                  "wz), found " + std::to_string(v.size()));
        const auto id = integer<std::int64_t>(r, v[0], "atom-ID");
        const auto it = index.find(id);
        if (it == index.end()) r.error("velocity of atom " + std::to_string(id) + ", which the Atoms section lacks");
        if (vel_set[it->second]) r.error("a second velocity line for atom " + std::to_string(id));
        vel_set[it->second] = 1;
        Atom& a = d.atoms[it->second];
        a.velocity = {number(r, v[1], "vx"), number(r, v[2], "vy"), number(r, v[3], "vz")};
        a.angular_velocity = {number(r, v[4], "wx"), number(r, v[5], "wy"), number(r, v[6], "wz")};
      });
      d.has_velocities = true;
    } else if (keyword == "Masses") {
      if (masses_read) r.error_at(at, "a second Masses section");
      masses_read = true;
      section_lines("Masses", static_cast<std::uint64_t>(d.atom_types), [](const auto&) {});
    } else if (keyword == "Pair Coeffs" || keyword == "PairIJ Coeffs") {
      if (pair_read) r.error_at(at, "a second pair coefficient section");
      pair_read = true;
      const auto nt = static_cast<std::uint64_t>(d.atom_types);
      section_lines(keyword, keyword == "Pair Coeffs" ? nt : nt * (nt + 1) / 2, [](const auto&) {});
    } else {
      double tmp = 0;
      split(keyword, w);
      if (!w.empty() && to_double(w[0], tmp) != 1)
        r.error_at(at, "a value line where a section keyword is expected: more lines than the "
                       "header announces (" + std::to_string(natoms) + " atoms)?");
      r.error_at(at, "section " + shown(keyword) +
                         " is not read by granule (atom_style sphere/granular: Atoms, Velocities, "
                         "Masses, Pair Coeffs)");
    }
    // the next keyword
    keyword.clear();
    hint.clear();
    while (r.next(l)) {
      const std::string_view body = trim(strip_comment(l));
      if (body.empty()) continue;
      keyword = std::string(body);
      keyword_line = r.line();
      const auto h = l.find('#');
      if (h != std::string::npos) hint = std::string(trim(std::string_view(l).substr(h + 1)));
      break;
    }
  }
  if (natoms > 0 && !atoms_read)
    r.error("the header says " + std::to_string(natoms) + " atoms, but there is no Atoms section");
  return d;
}

/// Reads a data file of atom_style sphere/granular; throws InputError naming the file and line.
inline DataFile read_data(const std::string& path, ReadLimits limits = {}) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(detail::data_field, path, "cannot open the file for reading");
  return read_data(in, path, limits);
}

// ---- into a Simulation ----------------------------------------------------------------------

namespace detail {

template <class Sim>
std::vector<IdPair> add_atoms(Sim& sim, std::span<const Atom> atoms, const char* field,
                              const std::string& source, const TypeMap& types, const AddOptions& opt,
                              bool velocities, bool angular_velocities) {
  auto where = [&](const Atom& a) {
    return (a.line ? "line " + std::to_string(a.line) + " (atom " : std::string("(atom ")) +
           std::to_string(a.id) + ", type " + std::to_string(a.type) + "): ";
  };
  if (!(opt.density_tolerance >= 0))
    throw InputError("density_tolerance", granule::detail::to_text(opt.density_tolerance), "must be >= 0");
  // everything checked before the first particle is added
  std::vector<ParticleSpec> specs(atoms.size());
  for (std::size_t k = 0; k < atoms.size(); ++k) {
    const Atom& a = atoms[k];
    const auto it = types.find(a.type);
    if (it == types.end())
      throw InputError(field, source, where(a) + "atom type " + std::to_string(a.type) +
                                          " has no material in the type map");
    const MaterialId m = it->second;
    if (to_underlying(m) >= sim.materials().size())
      throw InputError(field, source, where(a) + "the type map gives atom type " +
                                          std::to_string(a.type) + " material " +
                                          std::to_string(to_underlying(m)) + ", which the simulation lacks");
    if (!(std::isfinite(a.radius) && a.radius > 0))
      throw InputError(field, source, where(a) + "radius " + granule::detail::to_text(a.radius) +
                                          ": granule's particles need a radius > 0");
    const double rho = sim.materials().material(m).density;
    double file_rho = a.density, tol = opt.density_tolerance;
    const char* what = "density";
    if (!std::isfinite(file_rho) && std::isfinite(a.mass)) {  // a dump's mass column
      file_rho = a.mass / (4.0 / 3.0 * pi * a.radius * a.radius * a.radius);
      tol = 4 * opt.density_tolerance + 4 * std::numeric_limits<double>::epsilon();
      what = "density from its mass and radius";
    }
    if (std::isfinite(file_rho) && !(std::abs(file_rho - rho) <= tol * rho))
      throw InputError(field, source, where(a) + what + " " + granule::detail::to_text(file_rho) +
                                          " kg/m^3 differs from material " +
                                          std::to_string(to_underlying(m)) + "'s " +
                                          granule::detail::to_text(rho) +
                                          " kg/m^3 (granule's mass comes from the material)");
    specs[k] = {.position = a.position,
                .velocity = velocities && opt.velocities ? a.velocity : Vec3::Zero(),
                .angular_velocity = angular_velocities && opt.angular_velocities ? a.angular_velocity : Vec3::Zero(),
                .radius = a.radius,
                .material = m};
  }
  std::vector<IdPair> out;
  out.reserve(atoms.size());
  try {
    for (std::size_t k = 0; k < atoms.size(); ++k)
      out.push_back({atoms[k].id, sim.add_particle(specs[k])});
  } catch (const InputError& e) {  // undo (the store is as before) and say which atom
    for (std::size_t k = out.size(); k-- > 0;) sim.remove_particle(out[k].particle);
    const Atom& a = atoms[out.size()];
    throw InputError(field, source, where(a) + e.what());
  } catch (...) {
    for (std::size_t k = out.size(); k-- > 0;) sim.remove_particle(out[k].particle);
    throw;
  }
  return out;
}

}  // namespace detail

/// Adds the snapshot's atoms to `sim` (materials by `types`, positions, velocities, angular
/// velocities, radii; the file's forces are not used). Returns, in file order, each LIGGGHTS id
/// with the ParticleId it became. Everything is checked first; when add_particle refuses an atom
/// (outside the domain, behind a wall) the particles added so far are removed again and the
/// InputError names the atom's line.
template <class Sim>
std::vector<IdPair> add_particles(Sim& sim, const Snapshot& s, const TypeMap& types,
                                  const AddOptions& opt = {}) {
  return detail::add_atoms(sim, s.atoms, detail::dump_field, s.source, types, opt, s.has_velocity,
                           s.has_angular_velocity);
}

/// The same for a data file (velocities from its Velocities section, else zero).
template <class Sim>
std::vector<IdPair> add_particles(Sim& sim, const DataFile& d, const TypeMap& types,
                                  const AddOptions& opt = {}) {
  return detail::add_atoms(sim, d.atoms, detail::data_field, d.source, types, opt, d.has_velocities,
                           d.has_velocities);
}

// ---- writing --------------------------------------------------------------------------------

namespace detail {

inline void write_data_text(TextSink& out, const DataFile& d) {
  std::string title = d.title.empty() ? std::string("LIGGGHTS data file written by granule") : d.title;
  for (char& c : title)
    if (c == '\n' || c == '\r') c = ' ';
  out.add(title);
  out.add("\n\n");
  out.integer(d.atoms.size());
  out.add(" atoms\n");
  out.integer(std::max(d.atom_types, 1));
  out.add(" atom types\n\n");
  static constexpr const char* names[3] = {" xlo xhi\n", " ylo yhi\n", " zlo zhi\n"};
  for (int k = 0; k < 3; ++k) {
    out.number(d.box.lo[k]);
    out.add(' ');
    out.number(d.box.hi[k]);
    out.add(names[k]);
  }
  if (d.box.triclinic) {
    out.number(d.box.tilt[0]);
    out.add(' ');
    out.number(d.box.tilt[1]);
    out.add(' ');
    out.number(d.box.tilt[2]);
    out.add(" xy xz yz\n");
  }
  out.add("\nAtoms\n\n");  // no "# sphere" style hint: LIGGGHTS 3.8 takes the whole line as keyword
  for (const Atom& a : d.atoms) {
    out.integer(a.id);
    out.add(' ');
    out.integer(a.type);
    out.add(' ');
    out.number(2.0 * a.radius);
    out.add(' ');
    out.number(a.density);
    out.vec(a.position);
    if (d.has_image)
      for (int k : a.image) {
        out.add(' ');
        out.integer(k);
      }
    out.end_line();
  }
  if (d.has_velocities) {
    out.add("\nVelocities\n\n");
    for (const Atom& a : d.atoms) {
      out.integer(a.id);
      out.vec(a.velocity);
      out.vec(a.angular_velocity);
      out.end_line();
    }
  }
  out.flush();
}

template <class Sim>
concept WritableSimulation = requires(const Sim& sim) {
  sim.particles();
  sim.materials();
  sim.domain();
  sim.steps();
};

}  // namespace detail

/// The snapshot of a Simulation: columns id type x y z vx vy vz fx fy fz omegax omegay omegaz
/// radius, atoms sorted by id, ITEM: TIMESTEP = sim.steps(), the box of detail::output_box.
template <detail::WritableSimulation Sim>
Snapshot snapshot_of(const Sim& sim, const WriteOptions& opt = {}) {
  Snapshot s;
  s.timestep = static_cast<std::int64_t>(sim.steps());
  s.box = detail::output_box(sim.particles(), sim.domain());
  s.atoms = detail::atoms_of(sim, opt, false);
  s.columns = {"id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "fz",
               "omegax", "omegay", "omegaz", "radius"};
  s.has_type = s.has_velocity = s.has_force = s.has_angular_velocity = true;
  return s;
}

/// The data file of a Simulation: per-atom density = the material's, Velocities included, atom
/// types = the number of materials (or the largest type of WriteOptions::types).
template <detail::WritableSimulation Sim>
DataFile data_of(const Sim& sim, const WriteOptions& opt = {}) {
  DataFile d;
  d.title = "LIGGGHTS data file written by granule " + std::to_string(GRANULE_VERSION_MAJOR) + "." +
            std::to_string(GRANULE_VERSION_MINOR) + "." + std::to_string(GRANULE_VERSION_PATCH) +
            " (atom_style granular), step " + std::to_string(sim.steps());
  d.box = detail::output_box(sim.particles(), sim.domain());
  d.box.boundary = {};
  d.atoms = detail::atoms_of(sim, opt, true);
  int types = opt.types.empty() ? static_cast<int>(sim.materials().size()) : 1;
  for (const auto& mt : opt.types) types = std::max(types, mt.second);
  for (const Atom& a : d.atoms) types = std::max(types, a.type);
  d.atom_types = std::max(types, 1);
  d.has_velocities = true;
  return d;
}

/// The text of one dump snapshot: columns id type x y z, then vx vy vz, fx fy fz, omegax omegay
/// omegaz as the snapshot has them, radius (and density when it has it).
inline std::string dump_text(const Snapshot& s) {
  std::string text;
  detail::TextSink out(text);
  detail::write_snapshot(out, s);
  out.flush();
  return text;
}

/// The text of a data file (atom_style granular/sphere): header, Atoms (id type diameter density
/// x y z [nx ny nz]), and Velocities (id vx vy vz wx wy wz) when the file has them.
inline std::string data_text(const DataFile& d) {
  std::string text;
  detail::TextSink out(text);
  detail::write_data_text(out, d);
  return text;
}

/// Writes one snapshot as a dump custom file (dump_text), atomically.
inline void write_dump(const std::string& path, const Snapshot& s) {
  OutputFile f(path);
  detail::TextSink out(f);
  detail::write_snapshot(out, s);
  out.flush();
  f.commit();
}

/// Writes the Simulation's state as a dump custom file (snapshot_of), atomically.
template <detail::WritableSimulation Sim>
void write_dump(const std::string& path, const Sim& sim, const WriteOptions& opt = {}) {
  write_dump(path, snapshot_of(sim, opt));
}

/// Writes a data file that LIGGGHTS' read_data accepts (data_text), atomically.
inline void write_data(const std::string& path, const DataFile& d) {
  OutputFile f(path);
  detail::TextSink out(f);
  detail::write_data_text(out, d);
  f.commit();
}

/// Writes the Simulation's particles as a data file (data_of), atomically.
template <detail::WritableSimulation Sim>
void write_data(const std::string& path, const Sim& sim, const WriteOptions& opt = {}) {
  write_data(path, data_of(sim, opt));
}

/// Several snapshots in one dump file (as LIGGGHTS' `dump custom` without '*' in the name). The
/// file appears complete at close() (atomic; Mode::direct writes as it goes); destroyed by an
/// exception, it is discarded.
class DumpWriter {
 public:
  DumpWriter() = default;
  explicit DumpWriter(const std::string& path, OutputFile::Mode mode = OutputFile::Mode::atomic) {
    open(path, mode);
  }
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;
  /// Commits the file when destroyed normally (a write error is then lost: call close() to see
  /// it); discards it when destroyed by an exception unwinding the stack.
  ~DumpWriter() {
    if (!f_.is_open()) return;
    if (std::uncaught_exceptions() > unwinding_) {
      f_.discard();
      return;
    }
    try {
      f_.commit();
    } catch (const Error&) {  // a destructor cannot throw; close() reports it
    }
  }
  void open(const std::string& path, OutputFile::Mode mode = OutputFile::Mode::atomic) {
    f_.discard();
    unwinding_ = std::uncaught_exceptions();
    f_.open(path, mode);
  }
  void add(const Snapshot& s) {
    detail::TextSink out(f_);
    detail::write_snapshot(out, s);
    out.flush();
  }
  template <detail::WritableSimulation Sim>
  void add(const Sim& sim, const WriteOptions& opt = {}) {
    add(snapshot_of(sim, opt));
  }
  /// Finishes the file; throws Error naming it on any write error.
  void close() {
    if (f_.is_open()) f_.commit();
  }
  bool is_open() const { return f_.is_open(); }

 private:
  OutputFile f_;
  int unwinding_ = 0;
};

}  // namespace granule::io::liggghts
