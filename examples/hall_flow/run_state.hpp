// SPDX-License-Identifier: MIT
#pragma once
// The state of a Hall run besides the Simulation. RunState is everything advance() changes
// (phase, counters, flags, the flow record, the counting disc's per-particle state, the snapshot
// list) and goes into the checkpoint's user section; SetupFacts is what setup() derives from the
// case (sizes, time step), rebuilt by setup() on a resume and never saved.
// One function, serialize(), lists every saved field once; it runs with StateWriter to write the
// user section and with StateReader to read it back, so what is written and what is read are the
// same fields in the same order.
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <granule/analysis/mass_flow.hpp>
#include <granule/granule.hpp>
#include <granule/insert/size_distribution.hpp>
#include <granule/io/checkpoint.hpp>
#include <granule/io/vtk.hpp>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace hall {

using granule::insert::SizeClass;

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

/// Everything that changes during a run besides the Simulation itself. Each field is saved in
/// checkpoints: a new field goes into serialize() below and into tests/test_run_state.cpp.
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
  std::string solid_fraction_reason;  ///< why solid_fraction was not measured (empty: it was)
  std::vector<granule::FlowSample> flow;
  granule::MassFlowCounter counter;
  std::uint64_t vtk_frames = 0;
  double next_vtk_s = 0.0;
  std::vector<granule::io::PvdCollection::Entry> pvd;
  /// Cost of the segments before this one (a run stopped and resumed is several segments): wall
  /// and CPU seconds up to the checkpoint this segment resumed from, and how many segments that
  /// was. HallRunT::save_checkpoint adds the current segment's to the copy it saves.
  double wall_before_s = 0.0, cpu_before_s = 0.0;
  std::uint64_t segments_before = 0;
};

/// What setup() derives from the case and the particles; constant during a run.
struct SetupFacts {
  std::vector<SizeClass> classes;         ///< size classes of a generated cloud (psd_classes > 0)
  std::vector<double> realised{0, 0, 0};  ///< volume D10, D50, D90 of the cloud [m]
  double r_min = 0, r_max = 0;            ///< smallest and largest radius [m]
  double dt = 0;                          ///< time step [s]
  double t_rayleigh = 0;                  ///< Rayleigh time of the smallest particle [s]
  double mass0 = 0;                       ///< mass of all particles created [kg]
  double fill_grown = 0;                  ///< how far the fill region grew upwards [m]
  std::size_t created = 0;                ///< particles created
  int threads_used = 1;                   ///< threads of the core
};

// ---- checkpoint serialisation ----------------------------------------------------------------

/// S is T or const T: one serialize() serves the writer (const) and the reader.
template <class S, class T>
concept MaybeConst = std::same_as<std::remove_const_t<S>, T>;

/// One snapshot of the ParaView collection: time, file name, part.
template <class Ar, MaybeConst<granule::io::PvdCollection::Entry> E>
void serialize(Ar& ar, E& e) {
  ar(e.time, e.file, e.part);
}

/// The counting disc's crossing state (per-particle previous heights and counted flags, mass,
/// count, armed). The disc itself (plane, centre, radius) comes from the case and is not saved:
/// a counter read back keeps the disc it had.
template <class Ar, MaybeConst<granule::MassFlowCounter> C>
void serialize(Ar& ar, C& c) {
  std::vector<double> previous_heights = c.previous_heights();
  std::vector<unsigned char> counted = c.counted_flags();
  double mass = c.mass();
  std::uint64_t count = c.count();
  bool armed = c.armed();
  ar(previous_heights, counted, mass, count, armed);
  if constexpr (Ar::loading)
    c.restore(std::move(previous_heights), std::move(counted), mass, count, armed);
}

/// Every field of RunState, once, in the order of the checkpoint's user section.
template <class Ar, MaybeConst<RunState> S>
void serialize(Ar& ar, S& s) {
  ar(s.phase, s.phase_start_step, s.plug_open_s, s.plug_open_step);
  ar(s.discharge_end_s, s.empty_s, s.end_s, s.in_funnel_prev);
  ar(s.lost, s.lost_list);
  ar(s.clogged, s.settle_timeout, s.discharge_timeout, s.heap_timeout, s.stopped_early);
  ar(s.settle_ke_per_particle, s.final_ke_per_particle, s.solid_fraction, s.solid_fraction_reason);
  ar(s.flow, s.counter);
  ar(s.vtk_frames, s.next_vtk_s, s.pvd);
  ar(s.wall_before_s, s.cpu_before_s, s.segments_before);
}

namespace archive {
template <class T>
inline constexpr bool is_vector = false;
template <class T, class A>
inline constexpr bool is_vector<std::vector<T, A>> = true;
/// Stored as its bytes: standard-layout values owning no memory (numbers, enums, FlowSample,
/// LostParticle). A type holding a string or a vector needs a serialize().
template <class T>
concept Plain =
    std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T> && !std::is_pointer_v<T>;
template <class Ar, class T>
concept HasSerialize = requires(Ar& ar, T& v) { serialize(ar, v); };
}  // namespace archive

/// Writes fields into a checkpoint's user section: bool as one byte, a string or a vector of
/// plain values as its length and bytes, a vector of other values as its length and each
/// element, a type with a serialize() through it, other plain values as their bytes.
class StateWriter {
 public:
  static constexpr bool loading = false;
  explicit StateWriter(granule::CheckpointWriter& w) : w_(w) {}
  template <class... T>
  void operator()(const T&... v) {
    (put(v), ...);
  }

 private:
  template <class T>
  void put(const T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      w_.put<std::uint8_t>(v ? 1 : 0);
    } else if constexpr (std::is_same_v<T, std::string>) {
      w_.put_string(v);
    } else if constexpr (archive::is_vector<T>) {
      using E = typename T::value_type;
      if constexpr (archive::HasSerialize<StateWriter, const E>) {
        w_.put<std::uint64_t>(v.size());
        for (const E& e : v) put(e);
      } else {
        static_assert(archive::Plain<E>,
                      "a vector element needs to be plain data or have a serialize()");
        w_.put_vector(v);
      }
    } else if constexpr (archive::HasSerialize<StateWriter, const T>) {
      serialize(*this, v);
    } else {
      static_assert(archive::Plain<T>, "a field needs to be plain data or have a serialize()");
      w_.put(v);
    }
  }
  granule::CheckpointWriter& w_;
};

/// Reads fields back in the layout StateWriter writes; throws granule::CheckpointError when the
/// section is too short.
class StateReader {
 public:
  static constexpr bool loading = true;
  explicit StateReader(granule::CheckpointReader& r) : r_(r) {}
  template <class... T>
  void operator()(T&... v) {
    (get(v), ...);
  }

 private:
  template <class T>
  void get(T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      v = r_.get<std::uint8_t>() != 0;
    } else if constexpr (std::is_same_v<T, std::string>) {
      v = r_.get_string();
    } else if constexpr (archive::is_vector<T>) {
      using E = typename T::value_type;
      if constexpr (archive::HasSerialize<StateReader, E>) {
        const auto n = r_.get<std::uint64_t>();
        if (n > r_.remaining()) throw granule::CheckpointError("checkpoint: bad list length");
        v.clear();
        v.resize(n);
        for (E& e : v) get(e);
      } else {
        r_.get_vector(v);
      }
    } else if constexpr (archive::HasSerialize<StateReader, T>) {
      serialize(*this, v);
    } else {
      r_.get(v);
    }
  }
  granule::CheckpointReader& r_;
};

/// The checkpoint's user section for a run state.
inline std::vector<std::byte> state_bytes(const RunState& s) {
  granule::CheckpointWriter w;
  StateWriter out(w);
  out(s);
  return std::move(w.bytes());
}

/// Reads a user section written by state_bytes() into s (which is left part-read if it throws).
/// s.counter keeps its counting disc: only its crossing state is saved.
inline void read_state(std::span<const std::byte> bytes, RunState& s) {
  granule::CheckpointReader r(bytes);
  StateReader in(r);
  in(s);
}

/// Checks a run state read from a checkpoint against the restored simulation (its step count,
/// time, and the number of particles the run created): every value one the run could have
/// produced. Throws granule::CheckpointError naming the first field that is not, so a crafted or
/// damaged user section (a phase beyond `done`, counters beyond the step count) is refused
/// instead of running on from an impossible state.
inline void validate_state(const RunState& s, std::uint64_t steps, double time,
                           std::uint64_t created) {
  auto bad = [](const std::string& what) {
    throw granule::CheckpointError("checkpoint: run state: " + what);
  };
  const double t_max = time + 1e-9 * (1.0 + std::abs(time));
  auto when = [&](const char* name, double v) {  // a time of the run, or -1 (not yet)
    if (!std::isfinite(v) || v > t_max || (v < 0 && v != -1.0))
      bad(std::string(name) + " = " + std::to_string(v) + " is not a time of this run");
  };
  const auto phase = static_cast<std::underlying_type_t<Phase>>(s.phase);
  if (phase < static_cast<std::underlying_type_t<Phase>>(Phase::settle) ||
      phase > static_cast<std::underlying_type_t<Phase>>(Phase::done))
    bad("phase " + std::to_string(phase) + " is not a phase (settle, discharge, heap, done)");
  if (!std::isfinite(time) || time < 0) bad("simulated time is not finite");
  if (s.phase_start_step > steps) bad("phase_start_step is beyond the step count");
  if (s.plug_open_step > steps) bad("plug_open_step is beyond the step count");
  when("plug_open_s", s.plug_open_s);
  when("discharge_end_s", s.discharge_end_s);
  when("empty_s", s.empty_s);
  when("end_s", s.end_s);
  if ((s.phase == Phase::discharge || s.phase == Phase::heap) && s.plug_open_s < 0) bad("the plug is open but plug_open_s is unset");
  if (s.in_funnel_prev > created) bad("in_funnel_prev exceeds the particles created");
  if (s.lost != s.lost_list.size()) bad("lost does not match the list of lost particles");
  if (s.lost > created) bad("more particles lost than created");
  for (double v : {s.settle_ke_per_particle, s.final_ke_per_particle})
    if (!std::isfinite(v) || v < 0) bad("a kinetic energy is negative or not finite");
  if (!(s.solid_fraction >= 0 && s.solid_fraction <= 1)) bad("solid_fraction outside [0, 1]");
  double prev = -1.0;
  for (const auto& f : s.flow) {
    if (!std::isfinite(f.time) || f.time < prev || f.time > t_max)
      bad("flow record times are not increasing times of this run");
    if (!std::isfinite(f.mass) || f.mass < 0 || f.count > created)
      bad("flow record holds an impossible mass or count");
    prev = f.time;
  }
  if (!std::isfinite(s.counter.mass()) || s.counter.mass() < 0 || s.counter.count() > created)
    bad("counting disc holds an impossible mass or count");
  if (s.vtk_frames != s.pvd.size()) bad("vtk_frames does not match the snapshot list");
  for (double v : {s.wall_before_s, s.cpu_before_s})
    if (!std::isfinite(v) || v < 0) bad("the cost of the earlier segments is negative or not finite");
  if (s.solid_fraction_reason.size() > 4096) bad("solid_fraction_reason is too long");
  if (!std::isfinite(s.next_vtk_s)) bad("next_vtk_s is not finite");
  for (const auto& e : s.pvd) {
    bool ok = !e.file.empty() && e.file.size() < 256 && e.file.find("..") == std::string::npos &&
              e.file.front() != '/' && std::isfinite(e.time);
    for (char ch : e.file)
      ok = ok && ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                  ch == '_' || ch == '.' || ch == '/' || ch == '-');
    if (!ok) bad("a snapshot entry is not a file of this run's vtk folder");
  }
}

}  // namespace hall
