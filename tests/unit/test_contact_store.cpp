// SPDX-License-Identifier: MIT
// Contact history: PairContactStore keeps each pair's history across neighbour-list rebuilds
// (keyed by particle ids), WallContactStore carries sphere-wall history from pass to pass, and
// through Simulation a sticking Mindlin contact evolves identically whether the pair list is
// rebuilt every step (BruteForce), very often (VerletList with a tiny skin) or never (huge skin).
#include <granule/granule.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

using namespace granule;

namespace {
struct Tag {
  int value = 0;
};
ParticleStore four_particles() {
  ParticleStore ps;
  for (std::uint64_t k = 0; k < 4; ++k)
    ps.push_back(ParticleId{10 + k}, Vec3(k, 0, 0), Vec3::Zero(), Vec3::Zero(), 1, 1, 0);
  return ps;
}
}  // namespace

TEST_CASE("PairContactStore: remap transfers history by particle ids") {
  ParticleStore ps = four_particles();
  PairContactStore<Tag> store;
  const std::vector<PairIndex> first{{0, 1}, {1, 2}, {2, 3}};
  store.remap(first, ps);
  CHECK_FALSE(store.active(0));
  store.touch(0).value = 5;
  store.touch(1).value = 7;
  store.touch(2).value = 9;
  store.release(2);  // (12, 13) stops touching: its history is dropped
  // rebuilt list: reordered, one pair new, one gone
  const std::vector<PairIndex> second{{2, 3}, {0, 3}, {1, 2}, {0, 1}};
  store.remap(second, ps);
  CHECK(store.size() == 4);
  CHECK_FALSE(store.active(0));
  CHECK_FALSE(store.active(1));
  REQUIRE(store.active(2));
  REQUIRE(store.active(3));
  CHECK(store.history(2).value == 7);
  CHECK(store.history(3).value == 5);
  CHECK(store.touch(0).value == 0);  // a new contact starts fresh
  // after the particles are reordered in storage, keys (ids) still find their history
  const Index order[] = {3, 2, 1, 0};
  ps.permute(order);
  const std::vector<PairIndex> third{{3, 2}, {2, 1}};  // ids (10, 11), (11, 12)
  store.remap(third, ps);
  REQUIRE(store.active(0));
  REQUIRE(store.active(1));
  CHECK(store.history(0).value == 5);
  CHECK(store.history(1).value == 7);
  CHECK(store.key(0).a == 10);
  CHECK(store.key(0).b == 11);
  const auto saved = store.active_entries();
  CHECK(saved.size() == 2);
}

TEST_CASE("PairContactStore: a pass ends every contact it does not touch") {
  // Simulation calls begin_pass() before each step's contact tests and touch() for each touching
  // pair; a pair not touched in a pass has ended (its history is dropped), with no call for it.
  ParticleStore ps = four_particles();
  PairContactStore<Tag> store;
  const std::vector<PairIndex> list{{0, 1}, {1, 2}, {2, 3}};
  store.remap(list, ps);
  store.begin_pass();
  store.touch(0).value = 1;
  store.touch(1).value = 2;
  CHECK(store.touch(1).value == 2);  // touched twice in one pass: the same contact
  CHECK(store.active(0));
  CHECK(store.active(1));
  CHECK_FALSE(store.active(2));
  store.begin_pass();  // pair 1 stops touching, pair 0 goes on
  CHECK(store.touch(0).value == 1);
  CHECK(store.active(0));
  CHECK_FALSE(store.active(1));
  store.begin_pass();  // pair 1 touches again: a new contact
  CHECK(store.touch(1).value == 0);
  CHECK_FALSE(store.active(0));
  // a remap carries the contacts of the last pass only
  store.touch(1).value = 4;
  store.remap(list, ps);
  CHECK_FALSE(store.active(0));
  REQUIRE(store.active(1));
  CHECK(store.history(1).value == 4);
  store.begin_pass();
  CHECK(store.touch(1).value == 4);
}

TEST_CASE("PairContactStore: renumbering the stamps keeps the contacts and what the next pass sees") {
  // begin_pass renumbers before the 32-bit stamps wrap (after 4e9 passes); the renumbered store
  // must behave as before: the same active pairs, which then go on in the next pass.
  ParticleStore ps = four_particles();
  PairContactStore<Tag> store, plain;
  const std::vector<PairIndex> list{{0, 1}, {1, 2}, {2, 3}};
  for (PairContactStore<Tag>* s : {&store, &plain}) {
    s->remap(list, ps);
    for (int pass = 0; pass < 5; ++pass) {  // contact 0 from pass 0, 1 in passes 1 and 3, 2 in 4
      s->begin_pass();
      s->touch(0).value += 1;
      if (pass == 1 || pass == 3) s->touch(1).value += 10;
      if (pass == 4) s->touch(2).value += 100;
    }
  }
  store.renumber();
  for (std::size_t k = 0; k < 3; ++k) CHECK(store.active(k) == plain.active(k));
  for (PairContactStore<Tag>* s : {&store, &plain}) {
    s->begin_pass();
    s->touch(1);
    s->touch(2);
  }
  CHECK(store.history(1).value == plain.history(1).value);  // 0: it had ended in pass 4
  CHECK(store.history(1).value == 0);
  CHECK(store.history(2).value == 100);  // went on
  CHECK(plain.history(2).value == 100);
  CHECK_FALSE(store.active(0));
  CHECK(store.active_entries().size() == 2);
}

TEST_CASE("PairContactStore: remap of a large list = a reference map, over repeated rebuilds") {
  // 3000 particles with scattered ids, random pair lists (dense in ids: hash collisions and long
  // probe runs happen), about half the contacts active; after each rebuild every pair must carry
  // exactly the history it had (or none if it was inactive or new), checked against std::map.
  ParticleStore ps;
  std::mt19937_64 rng(9);
  for (std::uint64_t k = 0; k < 3000; ++k)
    ps.push_back(ParticleId{k * 7919 % 100003}, Vec3(0, 0, 0), Vec3::Zero(), Vec3::Zero(), 1, 1, 0);
  PairContactStore<Tag> store;
  std::map<std::pair<std::uint64_t, std::uint64_t>, int> reference;  // active contacts' histories
  std::vector<PairIndex> list;
  for (int round = 0; round < 6; ++round) {
    std::set<std::pair<Index, Index>> chosen;
    for (const PairIndex& p : list)  // 70 % of the last list survives the rebuild
      if (rng() % 10 < 7) chosen.insert({p.i, p.j});
    while (chosen.size() < 8000) {
      const auto i = static_cast<Index>(rng() % 3000), j = static_cast<Index>(rng() % 3000);
      if (i == j) continue;
      chosen.insert(ps.id[i] < ps.id[j] ? std::pair{i, j} : std::pair{j, i});
    }
    list.clear();
    for (const auto& [i, j] : chosen) list.push_back({i, j});
    std::shuffle(list.begin(), list.end(), rng);
    store.remap(list, ps);
    std::size_t carried = 0;
    for (std::size_t k = 0; k < list.size(); ++k) {
      const auto key = std::pair{ps.id[list[k].i], ps.id[list[k].j]};
      const auto it = reference.find(key);
      CHECK(store.active(k) == (it != reference.end()));
      if (it != reference.end() && store.active(k)) {
        CHECK(store.history(k).value == it->second);
        ++carried;
      }
    }
    if (round > 0) CHECK(carried > 1000);  // ~0.7 x 0.5 x 8000 histories really were carried
    // new contact states: about half active, with fresh values
    reference.clear();
    for (std::size_t k = 0; k < list.size(); ++k) {
      if (rng() % 2 == 0) {
        if (store.active(k)) store.release(k);
        continue;
      }
      const int v = static_cast<int>(rng() % 1000000) + 1;
      store.touch(k).value = v;
      reference[{ps.id[list[k].i], ps.id[list[k].j]}] = v;
    }
  }
}

TEST_CASE("WallContactStore: carry-over, fresh contacts, discarded passes, removal") {
  WallContactStore<Tag> store;
  store.begin();
  store.find(0, 1, 0).value = 3;
  store.find(0, 4, 0).value = 4;
  store.find(1, 1, 0).value = 5;
  store.end(true);
  CHECK(store.size() == 3);
  // next pass: (0,1) still touching, (0,4) ended, (1,1) touching, (1,2) new
  store.begin();
  CHECK(store.find(0, 1, 0).value == 3);
  store.find(1, 1, 0).value += 1;
  CHECK(store.find(1, 2, 0).value == 0);
  store.end(true);
  CHECK(store.size() == 3);
  // a discarded pass (set-up evaluation) changes nothing
  store.begin();
  store.find(0, 1, 0).value = 100;
  store.end(false);
  store.begin();
  CHECK(store.find(0, 1, 0).value == 3);
  CHECK(store.find(1, 1, 0).value == 6);
  store.find(1, 2, 0).value = 8;
  store.end(true);
  // particle 1 removed, the last particle (index 2) moves into its place
  store.on_remove(1, 2);
  REQUIRE(store.size() == 1);
  CHECK(store.entries()[0].slot == 1);
  CHECK(store.entries()[0].particle == 1);
  CHECK(store.entries()[0].history.value == 8);
}

TEST_CASE("a sticking Mindlin contact keeps its history across neighbour-list rebuilds") {
  // Two spheres pressed together by external forces, translating together at 0.5 m/s (so a
  // VerletList with a small skin rebuilds often) and sheared slowly (sticking: mu = 1). Any loss
  // of the tangential displacement at a rebuild would reset the spring and change the motion.
  using Model = Contact<Hertz, Mindlin, Cdt>;
  auto run = [](auto search, std::size_t& builds) {
    Simulation<Model, VelocityVerlet, decltype(search)> sim({.dt = 1e-7}, Model{}, VelocityVerlet{},
                                                            search);
    const MaterialId m = sim.add_material({.young = 1e8, .poisson = 0.3, .density = 2500});
    sim.set_pair(m, m, {.restitution = 0.5, .sliding = 1.0, .rolling = 0.1});
    const double r = 1e-3;
    const ParticleId a = sim.add_particle(
        {.position = {0, 0, 0}, .velocity = {0.5, 0, 0}, .radius = r, .material = m});
    const ParticleId b = sim.add_particle({.position = {0, 0, 1.999 * r},
                                           .velocity = {0.5, 0.01, 0}, .radius = r, .material = m});
    sim.set_external_force(a, {0, 0, 0.05});
    sim.set_external_force(b, {0, 0, -0.05});
    sim.run(20000);
    if constexpr (requires { sim.search().builds(); }) builds = sim.search().builds();
    const auto entries = sim.pair_histories().active_entries();
    const double spring = entries.size() == 1 ? entries[0].history.t.displacement.norm() : -1.0;
    return std::tuple{sim.position(b), sim.angular_velocity(b), spring};
  };
  std::size_t b0 = 0, b1 = 0, b2 = 0;
  const auto ref = run(BruteForce{}, b0);
  const auto often = run(VerletList<CellGrid>(1e-6), b1);
  const auto never = run(VerletList<CellGrid>(1.0), b2);
  MESSAGE("rebuilds with skin 1 um: ", b1, ", with skin 1 m: ", b2);
  CHECK(b1 > 100);
  CHECK(b2 == 1);
  const auto& [x_ref, w_ref, s_ref] = ref;
  CHECK((std::get<0>(often) - x_ref).norm() < 1e-12);
  CHECK((std::get<0>(never) - x_ref).norm() < 1e-12);
  CHECK((std::get<1>(often) - w_ref).norm() < 1e-9 * w_ref.norm());
  CHECK(std::get<2>(often) == doctest::Approx(s_ref).epsilon(1e-9));
  CHECK(std::get<2>(never) == doctest::Approx(s_ref).epsilon(1e-9));
  // the contact is still on and its tangential spring is loaded (so the comparison has teeth)
  MESSAGE("tangential spring length ", s_ref, " m");
  CHECK(s_ref > 1e-9);
  CHECK(w_ref.norm() > 0);
}
