// SPDX-License-Identifier: MIT
#pragma once
// NoRolling: no rolling resistance torque.
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <string_view>

namespace granule {

struct NoRolling {
  static constexpr std::string_view name = "no_rolling";
  struct Params {};
  Params make_params(const MaterialPair&) const { return {}; }
  template <class T>
  Vec3T<T> torque(const ContactGeometry<T>&, const Params&, const NormalForce<T>&,
                  NoHistory&) const {
    return Vec3T<T>::Zero();
  }
};

}  // namespace granule
