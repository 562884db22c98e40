// SPDX-License-Identifier: MIT
#pragma once
// NoFriction: the tangential law of frictionless spheres (F_t = 0).
#include <granule/core/contact_geometry.hpp>
#include <granule/core/contact_results.hpp>
#include <granule/core/materials.hpp>

#include <string_view>

namespace granule {

struct NoFriction {
  static constexpr std::string_view name = "no_friction";
  struct Params {};
  Params make_params(const MaterialPair&) const { return {}; }
  template <class T>
  TangentialForce<T> force(const ContactGeometry<T>&, const Params&, const NormalForce<T>&,
                           NoHistory&) const {
    return {Vec3T<T>::Zero()};
  }
};

}  // namespace granule
