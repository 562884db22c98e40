// SPDX-License-Identifier: MIT
// The checkpoint serialisation of RunState (run_state.hpp): a state with a non-default value in
// every field comes back field for field through state_bytes() and read_state(), reading replaces
// what the target held, the reader consumes exactly what the writer wrote, and every truncated
// section is refused.
#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "../run_state.hpp"

using namespace hall;
using granule::ParticleId;

namespace {

/// Converts to any type; used unevaluated only, to count an aggregate's fields.
struct AnyField {
  template <class T>
  operator T() const;  // NOLINT(google-explicit-constructor)
};

/// Number of fields of the aggregate T: the most initialisers T{...} accepts.
template <class T, class... A>
constexpr std::size_t field_count() {
  if constexpr (requires { T{A{}..., AnyField{}}; })
    return field_count<T, A..., AnyField>();
  else
    return sizeof...(A);
}

/// Equal bits: a NaN (a particle the counting disc has not seen yet) equals itself.
bool same(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

/// A state in which no field has its default value.
RunState sample() {
  RunState s;
  s.phase = Phase::heap;
  s.phase_start_step = 41234;
  s.plug_open_s = 0.16;
  s.plug_open_step = 32000;
  s.discharge_end_s = 0.2125;
  s.empty_s = 0.2015;
  s.end_s = 0.38;
  s.in_funnel_prev = 17;
  s.lost = 2;
  s.lost_list = {
      {ParticleId{5}, 0.25, 50000, {1e-3, -2e-3, -0.05}, {0.1, 0.2, -1.5}, 2e-5, 3e-10},
      {ParticleId{977}, 0.3, 60000, {4e-3, 5e-3, -0.06}, {-0.3, 0.0, -2.5}, 1e-5, 4e-11}};
  s.clogged = true;
  s.settle_timeout = true;
  s.discharge_timeout = true;
  s.heap_timeout = true;
  s.stopped_early = true;
  s.settle_ke_per_particle = 1.5e-12;
  s.final_ke_per_particle = 2.5e-14;
  s.solid_fraction = 0.583;
  s.solid_fraction_reason = "the settled fill is too shallow";
  s.flow = {{0.16, 0.0, 0, 1000}, {0.161, 1.25e-5, 12, 988}, {0.162, 2.5e-5, 25, 975}};
  s.counter = granule::MassFlowCounter(-0.01, 0.0, 0.0, 0.005);
  s.counter.restore({0.012, -0.02, std::numeric_limits<double>::quiet_NaN(), 0.03}, {0, 1, 0, 1},
                    4.5e-4, 2, true);
  s.vtk_frames = 3;
  s.next_vtk_s = 0.065;
  s.pvd = {{0.0, "vtk/particles_00000.vtu", 0},
           {0.02, "vtk/particles_00001.vtu", 0},
           {0.04, "vtk/particles_00002.vtu", 1}};
  s.wall_before_s = 123.25;
  s.cpu_before_s = 98.5;
  s.segments_before = 2;
  return s;
}

/// Checks every field of b against a.
void check_equal(const RunState& a, const RunState& b) {
  CHECK(b.phase == a.phase);
  CHECK(b.phase_start_step == a.phase_start_step);
  CHECK(same(b.plug_open_s, a.plug_open_s));
  CHECK(b.plug_open_step == a.plug_open_step);
  CHECK(same(b.discharge_end_s, a.discharge_end_s));
  CHECK(same(b.empty_s, a.empty_s));
  CHECK(same(b.end_s, a.end_s));
  CHECK(b.in_funnel_prev == a.in_funnel_prev);
  CHECK(b.lost == a.lost);
  REQUIRE(b.lost_list.size() == a.lost_list.size());
  for (std::size_t k = 0; k < a.lost_list.size(); ++k) {
    const auto &p = a.lost_list[k], &q = b.lost_list[k];
    CAPTURE(k);
    CHECK(q.id == p.id);
    CHECK(same(q.time, p.time));
    CHECK(q.step == p.step);
    CHECK(q.position == p.position);
    CHECK(q.velocity == p.velocity);
    CHECK(same(q.radius, p.radius));
    CHECK(same(q.mass, p.mass));
  }
  CHECK(b.clogged == a.clogged);
  CHECK(b.settle_timeout == a.settle_timeout);
  CHECK(b.discharge_timeout == a.discharge_timeout);
  CHECK(b.heap_timeout == a.heap_timeout);
  CHECK(b.stopped_early == a.stopped_early);
  CHECK(same(b.settle_ke_per_particle, a.settle_ke_per_particle));
  CHECK(same(b.final_ke_per_particle, a.final_ke_per_particle));
  CHECK(same(b.solid_fraction, a.solid_fraction));
  CHECK(b.solid_fraction_reason == a.solid_fraction_reason);
  REQUIRE(b.flow.size() == a.flow.size());
  for (std::size_t k = 0; k < a.flow.size(); ++k) {
    CAPTURE(k);
    CHECK(same(b.flow[k].time, a.flow[k].time));
    CHECK(same(b.flow[k].mass, a.flow[k].mass));
    CHECK(b.flow[k].count == a.flow[k].count);
    CHECK(b.flow[k].inside == a.flow[k].inside);
  }
  const auto &ha = a.counter.previous_heights(), &hb = b.counter.previous_heights();
  REQUIRE(hb.size() == ha.size());
  for (std::size_t k = 0; k < ha.size(); ++k) CHECK(same(hb[k], ha[k]));
  CHECK(b.counter.counted_flags() == a.counter.counted_flags());
  CHECK(same(b.counter.mass(), a.counter.mass()));
  CHECK(b.counter.count() == a.counter.count());
  CHECK(b.counter.armed() == a.counter.armed());
  CHECK(b.vtk_frames == a.vtk_frames);
  CHECK(same(b.next_vtk_s, a.next_vtk_s));
  REQUIRE(b.pvd.size() == a.pvd.size());
  for (std::size_t k = 0; k < a.pvd.size(); ++k) {
    CAPTURE(k);
    CHECK(same(b.pvd[k].time, a.pvd[k].time));
    CHECK(b.pvd[k].file == a.pvd[k].file);
    CHECK(b.pvd[k].part == a.pvd[k].part);
  }
  CHECK(same(b.wall_before_s, a.wall_before_s));
  CHECK(same(b.cpu_before_s, a.cpu_before_s));
  CHECK(b.segments_before == a.segments_before);
}

}  // namespace

TEST_CASE("RunState's fields are the ones serialize() and this test list") {
  // A field added to RunState must be added to serialize() (run_state.hpp) and to check_equal().
  CHECK(field_count<RunState>() == 27);
}

TEST_CASE("every field of RunState survives the checkpoint round trip") {
  const RunState a = sample();
  const std::vector<std::byte> bytes = state_bytes(a);
  RunState b;
  read_state(bytes, b);
  check_equal(a, b);
  CHECK(state_bytes(b) == bytes);  // written again: the same bytes
}

TEST_CASE("reading replaces what the state held") {
  // load_checkpoint reads into the state setup() left: lists must be replaced, not appended to
  const RunState a = sample();
  RunState b;
  b.lost_list.resize(5);
  b.flow.resize(7);
  b.pvd = {{1.0, "other.vtu", 2}, {2.0, "other2.vtu", 2}, {3.0, "x", 0}, {4.0, "y", 0}};
  b.counter.restore(std::vector<double>(9, 1.0), std::vector<unsigned char>(9, 1), 1.0, 9, false);
  read_state(state_bytes(a), b);
  check_equal(a, b);
}

TEST_CASE("the reader consumes exactly what the writer wrote") {
  const std::vector<std::byte> bytes = state_bytes(sample());
  granule::CheckpointReader r(bytes);
  StateReader in(r);
  RunState b;
  in(b);
  CHECK(r.remaining() == 0);
}

TEST_CASE("a truncated user section is refused") {
  const std::vector<std::byte> bytes = state_bytes(sample());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    CAPTURE(n);
    RunState b;
    CHECK_THROWS_AS(read_state(std::span(bytes).first(n), b), granule::CheckpointError);
  }
}
