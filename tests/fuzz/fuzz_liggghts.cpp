// SPDX-License-Identifier: MIT
// libFuzzer target: the LIGGGHTS readers (io/liggghts.hpp) must turn any input text into either
// snapshots / a data file or a granule::InputError; they must never crash, hang, read out of
// bounds, allocate for counts the text does not hold, or throw anything else. What was read is
// written (dump_text, data_text) and read again: the same atoms, bit for bit.
// Build and run: bash .ci/fuzz.sh (time per run in liggghts.seconds).
#include <granule/io/liggghts.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

namespace {

namespace lg = granule::io::liggghts;

void require(bool ok) {
  if (!ok) std::abort();  // a round trip that changed an atom: a finding
}

void check_same(const std::vector<lg::Atom>& a, const std::vector<lg::Atom>& b, bool velocity,
                bool spin) {
  require(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    require(a[k].id == b[k].id && a[k].type == b[k].type && a[k].radius == b[k].radius);
    require(a[k].position == b[k].position);
    if (velocity) require(a[k].velocity == b[k].velocity);
    if (spin) require(a[k].angular_velocity == b[k].angular_velocity);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const lg::ReadLimits limits{.max_atoms = 1u << 20, .max_line = 4096, .max_atom_types = 1000};
  try {  // as a dump: every snapshot, each written and read back
    std::istringstream in(text);
    lg::DumpReader r(in, "fuzz.dump", limits);
    lg::Snapshot s;
    for (int k = 0; k < 64 && r.next(s); ++k) {
      std::istringstream again(lg::dump_text(s));
      lg::Snapshot t;
      require(lg::DumpReader(again, "again.dump", limits).next(t));
      check_same(s.atoms, t.atoms, s.has_velocity, s.has_angular_velocity);
      require(t.timestep == s.timestep);
    }
  } catch (const granule::InputError&) {
  }
  try {  // as a data file
    std::istringstream in(text);
    const lg::DataFile d = lg::read_data(in, "fuzz.data", limits);
    std::istringstream again(lg::data_text(d));
    const lg::DataFile e = lg::read_data(again, "again.data", limits);
    check_same(d.atoms, e.atoms, d.has_velocities, d.has_velocities);
    require(e.atom_types == std::max(d.atom_types, 1) && e.box.lo == d.box.lo && e.box.hi == d.box.hi);
  } catch (const granule::InputError&) {
  }
  return 0;
}
