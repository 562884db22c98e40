// SPDX-License-Identifier: MIT
// A rolling law whose torque() is a template on the number type but whose History is a plain
// struct (no `template <class T> struct State`): the batched kernel cannot hold its state for a
// batch of contacts, so a user who requires the model to run batched must get a sentence.
#include <granule/granule.hpp>
struct UserLaw {
  struct Params {};
  Params make_params(const granule::MaterialPair&) const { return {}; }
  struct History {
    granule::Vec3 torque = granule::Vec3::Zero();
  };
  template <class T>
  granule::Vec3T<T> torque(const granule::ContactGeometry<T>&, const Params&, const granule::NormalForce<T>&,
                           History&) const {
    return granule::Vec3T<T>::Zero();
  }
};
static_assert(granule::check_batched_model<granule::Contact<granule::Hertz, granule::Mindlin, UserLaw>>());
int main() {}
