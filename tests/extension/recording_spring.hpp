// SPDX-License-Identifier: MIT
#pragma once
// A user normal law whose per-contact history holds heap data: a linear spring (stiffness k,
// no damping) that records the overlap of each of its contact's first steps in a std::vector.
// Such a History cannot be stored bytewise; with `Serialising = true` it writes and reads
// itself (write_state / read_state), which is what a checkpoint then uses.
#include <granule/granule.hpp>

#include <cstdint>
#include <string_view>
#include <vector>

template <bool Serialising>
struct RecordingSpring {
  static constexpr std::string_view name = "recording_spring";
  double stiffness = 1.0e4;  // [N/m]
  struct Params {};
  Params make_params(const granule::MaterialPair&) const { return {}; }
  struct History {
    std::vector<double> overlaps;  // the first steps' overlaps [m]
    bool operator==(const History&) const = default;
    template <class W>
    void write_state(W& w) const
      requires Serialising
    {
      w.put_vector(overlaps);
    }
    template <class R>
    void read_state(R& r)
      requires Serialising
    {
      r.get_vector(overlaps);
    }
  };
  granule::NormalForce<double> force(const granule::ContactGeometry<double>& g, const Params&, History& h) const {
    if (g.update_history && h.overlaps.size() < 8) h.overlaps.push_back(g.overlap);
    const double f = stiffness * g.overlap;
    return {.total = f, .elastic = f, .kn = stiffness, .kt = stiffness, .gamma_n = 0.0, .gamma_t = 0.0};
  }
};
