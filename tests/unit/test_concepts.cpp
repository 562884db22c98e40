// SPDX-License-Identifier: MIT
// Every stock policy satisfies its concept (checked at compile time), and things that are not
// policies do not. The negative cases guard against concepts that accept anything.
#include <granule/granule.hpp>

#include <doctest/doctest.h>

using namespace granule;

static_assert(NormalLaw<Hertz>);
static_assert(NormalLaw<Hooke>);
static_assert(TangentialLaw<Mindlin>);
static_assert(TangentialLaw<NoFriction>);
static_assert(RollingLaw<Cdt>);
static_assert(RollingLaw<NoRolling>);
static_assert(ContactModel<Contact<Hertz, Mindlin, Cdt>>);
static_assert(ContactModel<Contact<Hooke, Mindlin, Cdt>>);
static_assert(ContactModel<Contact<Hertz>>);
static_assert(ContactModel<Contact<Hooke, NoFriction, NoRolling>>);
static_assert(Integrator<VelocityVerlet>);
static_assert(Integrator<SymplecticEuler>);
static_assert(NeighbourSearch<BruteForce>);
static_assert(NeighbourSearch<CellGrid>);
static_assert(NeighbourSearch<VerletList<CellGrid>>);
static_assert(NeighbourSearch<VerletList<BruteForce>>);
static_assert(Wall<Plane>);
static_assert(Wall<Disk>);
static_assert(Wall<Cylinder>);
static_assert(Wall<ConeFrustum>);

// histories: Mindlin keeps one, the others none (zero bytes in Contact::History)
static_assert(has_history_v<Mindlin>);
static_assert(!has_history_v<Hertz> && !has_history_v<Hooke> && !has_history_v<Cdt>);
static_assert(std::is_empty_v<Contact<Hertz, NoFriction, NoRolling>::History>);
// (Contact<Hertz, Mindlin, Cdt>::History is 32 bytes, not Mindlin's 24: its two NoHistory
//  members are of the same empty type and may not share an address; reported, not asserted.)

// negative cases: slots are not interchangeable and plain types are not policies
static_assert(!NormalLaw<Mindlin>);
static_assert(!NormalLaw<Cdt>);
static_assert(!TangentialLaw<Hertz>);
static_assert(!RollingLaw<Mindlin>);
static_assert(!NormalLaw<int>);
static_assert(!ContactModel<Hertz>);
static_assert(!Integrator<Hertz>);
static_assert(!NeighbourSearch<Plane>);
static_assert(!Wall<Hertz>);

TEST_CASE("stock policies satisfy their concepts (static_assert in this file)") {
  // the checks above run at compile time; at run time, the names composed by Contact
  CHECK(Contact<Hertz, Mindlin, Cdt>::name() == "hertz+mindlin+cdt");
  CHECK(Contact<Hooke>::name() == "hooke+no_friction+no_rolling");
}

TEST_CASE("KernelPolicy names itself for logs") {
  static_assert(to_string(KernelPolicy::simd) == "simd" && to_string(KernelPolicy::scalar) == "scalar");
  CHECK(to_string(KernelPolicy::simd) != to_string(KernelPolicy::scalar));
}
