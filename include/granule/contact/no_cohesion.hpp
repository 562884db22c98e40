// SPDX-License-Identifier: MIT
#pragma once
// NoCohesion: no cohesive force (Contact's default fourth law; Contact skips it entirely, so a
// model without cohesion computes exactly what it computed before the slot existed).
#include <granule/core/contact_geometry.hpp>
#include <granule/core/materials.hpp>

#include <string_view>

namespace granule {

struct NoCohesion {
  static constexpr std::string_view name = "no_cohesion";
  struct Params {};
  Params make_params(const MaterialPair&) const { return {}; }
  template <class T>
  T force(const ContactGeometry<T>&, const Params&) const {
    return T(0.0);
  }
};

}  // namespace granule
