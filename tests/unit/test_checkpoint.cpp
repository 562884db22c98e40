// SPDX-License-Identifier: MIT
// Checkpoint/restart (io/checkpoint.hpp): a run stopped, written, read into a freshly built
// simulation and continued ends bit for bit where the uninterrupted run ends -- across neighbour
// list rebuilds and a plug removal -- and bad files are refused with a clear error.
#include <granule/granule.hpp>
#include <granule/io/checkpoint.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>

using namespace granule;

namespace {
using Model = Contact<Hertz, Mindlin, Cdt>;
using Sim = Simulation<Model, VelocityVerlet, VerletList<CellGrid>>;

struct Funnel {
  // spatial reordering every 3 list builds, so reorders happen before and after the restart
  explicit Funnel(int threads)
      : sim{Config{.dt = 2e-5, .gravity = {0, 0, -9.81}, .threads = threads, .reorder_interval = 3,
                   .reorder_min_particles = 100},
            Model{Hertz{.limit_force = true}, {}, {}}} {}
  Sim sim;
  WallId plug{};
};

/// A small funnel (cone + plug) filled with 300 polydisperse spheres placed on a lattice.
std::unique_ptr<Funnel> make_funnel(double young = 1e6, int threads = 1) {
  auto f = std::make_unique<Funnel>(threads);
  Sim& sim = f->sim;
  const MaterialId m = sim.add_material({.young = young, .poisson = 0.3, .density = 2500});
  sim.set_pair(m, m, {.restitution = 0.3, .sliding = 0.5, .rolling = 0.3});
  sim.add_wall(ConeFrustum{{0, 0, 0}, {0, 0, 1}, 0.004, 0.02, 0.5236}, m);
  f->plug = sim.add_wall(Disk{{0, 0, 0}, {0, 0, 1}, 0.005}, m);
  sim.add_wall(Plane{{0, 0, -0.02}, {0, 0, 1}}, m);
  sim.set_domain({.lo = {-0.05, -0.05, -0.03}, .hi = {0.05, 0.05, 0.1}});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.6e-3, 1.0e-3);
  int placed = 0;
  for (int k = 0; placed < 300; ++k) {
    const double x = -0.012 + 0.0022 * (k % 12), y = -0.012 + 0.0022 * ((k / 12) % 12);
    const double z = 0.012 + 0.0022 * (k / 144);
    if (x * x + y * y > 0.009 * 0.009) continue;
    sim.add_particle({.position = {x, y, z}, .radius = u(rng), .material = m});
    ++placed;
  }
  return f;
}

/// Advances to `step`, removing the plug at step 1500 as the Hall meter does.
void advance(Funnel& f, std::uint64_t step) {
  while (f.sim.steps() < step) {
    if (f.sim.steps() == 1500) {
      f.sim.set_wall_enabled(f.plug, false);
      f.sim.reset_wall_histories();
    }
    f.sim.step();
  }
}

bool same_bits(const ParticleStore& a, const ParticleStore& b) {
  if (a.size() != b.size()) return false;
  bool same = true;
  auto cmp = [&](const auto& fa, const auto& fb) {
    using F = std::remove_cvref_t<decltype(fa)>;
    if constexpr (std::is_same_v<F, Field3>) {
      for (int k = 0; k < 3; ++k)
        same = same && std::memcmp(fa.col(k), fb.col(k), a.size() * sizeof(double)) == 0;
    } else {
      same = same && std::memcmp(fa.data(), fb.data(), a.size() * sizeof(fa[0])) == 0;
    }
  };
  auto& ma = const_cast<ParticleStore&>(a);
  auto& mb = const_cast<ParticleStore&>(b);
  cmp(ma.position, mb.position), cmp(ma.velocity, mb.velocity);
  cmp(ma.angular_velocity, mb.angular_velocity), cmp(ma.force, mb.force), cmp(ma.torque, mb.torque);
  cmp(ma.radius, mb.radius), cmp(ma.id, mb.id);
  return same;
}
}  // namespace

TEST_CASE("restart continues bit for bit across list rebuilds, reorders and a plug removal") {
  int threads = 1;  // the same thread count before and after the restart (2 needs OpenMP)
  SUBCASE("1 thread") { threads = 1; }
  SUBCASE("2 threads") { threads = 2; }
  CAPTURE(threads);
  auto full = make_funnel(1e6, threads);
  advance(*full, 3000);
  const std::size_t builds_full = full->sim.search().builds();

  auto first = make_funnel(1e6, threads);
  advance(*first, 1000);
  const std::size_t builds_at_stop = first->sim.search().builds();
  const std::string user = "phase=settle";
  const auto image = checkpoint_bytes(first->sim, std::as_bytes(std::span(user)));
  first.reset();

  auto resumed = make_funnel(1e6, threads);
  const auto back = restore_checkpoint_bytes(resumed->sim, image);
  CHECK(std::string(reinterpret_cast<const char*>(back.data()), back.size()) == user);
  CHECK(resumed->sim.steps() == 1000);
  advance(*resumed, 3000);

  CHECK(builds_full > builds_at_stop + 2);  // the continuation crossed several rebuilds
  CHECK(resumed->sim.search().builds() == builds_full);
  CHECK(resumed->sim.time() == full->sim.time());
  CHECK(resumed->sim.pair_contact_count() == full->sim.pair_contact_count());
  CHECK(resumed->sim.lost_particles().size() == full->sim.lost_particles().size());
  CHECK(same_bits(resumed->sim.particles(), full->sim.particles()));
  // the plug was removed in both: particles have left the funnel
  double zmin = 1;
  for (std::size_t i = 0; i < full->sim.size(); ++i) zmin = std::min(zmin, full->sim.particles().position.get(i).z());
  CHECK(zmin < -0.002);
}

TEST_CASE("checkpoint files are written atomically and read back") {
  const auto dir = std::filesystem::temp_directory_path() / "granule_ckpt_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "run.ckpt").string();
  auto a = make_funnel();
  advance(*a, 200);
  save_checkpoint(path, a->sim);
  CHECK(std::filesystem::exists(path));
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
  auto b = make_funnel();
  load_checkpoint(path, b->sim);
  advance(*a, 400);
  advance(*b, 400);
  CHECK(same_bits(a->sim.particles(), b->sim.particles()));
  std::filesystem::remove_all(dir);
}

TEST_CASE("truncated, corrupted and mismatched checkpoints are refused with a clear error") {
  auto a = make_funnel();
  advance(*a, 100);
  const auto image = checkpoint_bytes(a->sim);
  auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const CheckpointError& e) {
      return e.what();
    }
    return "(no error)";
  };
  auto fresh = make_funnel();
  {
    auto cut = image;
    cut.resize(cut.size() / 2);
    CHECK(message([&] { restore_checkpoint_bytes(fresh->sim, cut); }).find("checksum") != std::string::npos);
  }
  {
    auto bad = image;
    bad[bad.size() / 3] ^= std::byte{0x40};
    CHECK(message([&] { restore_checkpoint_bytes(fresh->sim, bad); }).find("checksum") != std::string::npos);
  }
  {
    auto bad = image;
    bad[0] = std::byte{'X'};
    CHECK(message([&] { restore_checkpoint_bytes(fresh->sim, bad); }).find("magic") != std::string::npos);
  }
  CHECK(message([&] { restore_checkpoint_bytes(fresh->sim, std::span(image).first(10)); }) != "(no error)");
  {
    auto other = make_funnel(2e6);  // another Young's modulus
    CHECK(message([&] { restore_checkpoint_bytes(other->sim, image); }).find("material 0 differs") !=
          std::string::npos);
  }
  {
    Simulation<Contact<Hooke, Mindlin, Cdt>, VelocityVerlet, VerletList<CellGrid>> hooke({.dt = 2e-5});
    CHECK(message([&] { restore_checkpoint_bytes(hooke, image); }).find("contact model differs") !=
          std::string::npos);
  }
  CHECK(message([&] { load_checkpoint("/nonexistent/granule.ckpt", fresh->sim); }).find("cannot open") !=
        std::string::npos);
}

TEST_CASE("restart: the pair list is split over the threads as in the uninterrupted run") {
  // The Simulation weighs each candidate by whether it touched at the list's build (at the
  // list's reference positions, which the checkpoint keeps), not by the current contacts:
  // a split from the current state would differ after a restart whenever contacts have changed
  // since the last build (and with it the order of the force sums, so the bits). The stop is
  // made at such a step.
  if (!parallel::has_openmp) {
    MESSAGE("built without OpenMP: one thread, nothing is split");
    return;
  }
  auto full = make_funnel(1e6, 2);
  advance(*full, 2000);  // discharging (the plug went at 1500): many contacts, changing
  const auto touching = [](const Sim& sim, const double* x, const double* y, const double* z) {
    std::vector<std::uint8_t> t;
    const double* r = sim.particles().radius.data();
    for (const PairIndex& p : sim.search().pairs()) {
      const double dx = x[p.i] - x[p.j], dy = y[p.i] - y[p.j], dz = z[p.i] - z[p.j];
      t.push_back(dx * dx + dy * dy + dz * dz < (r[p.i] + r[p.j]) * (r[p.i] + r[p.j]) ? 1 : 0);
    }
    return t;
  };
  std::size_t changed = 0;
  while (full->sim.steps() < 2400 && changed == 0) {
    advance(*full, full->sim.steps() + 1);
    const Sim& s = full->sim;
    const std::size_t n = s.size();
    const auto x0 = s.search().reference_positions();
    REQUIRE(x0.size() == 3 * n);
    const auto then = touching(s, x0.data(), x0.data() + n, x0.data() + 2 * n);
    const auto now = touching(s, s.particles().position.col(0), s.particles().position.col(1),
                              s.particles().position.col(2));
    changed = 0;
    for (std::size_t k = 0; k < then.size(); ++k) changed += then[k] != now[k];
  }
  REQUIRE(changed > 0);  // contacts have changed since the last build
  const auto image = checkpoint_bytes(full->sim, {});
  auto resumed = make_funnel(1e6, 2);
  restore_checkpoint_bytes(resumed->sim, image);
  const std::uint64_t stop = full->sim.steps();
  advance(*full, stop + 1);
  advance(*resumed, stop + 1);
  const auto a = full->sim.thread_chunks(), b = resumed->sim.thread_chunks();
  REQUIRE(a.size() == 3);
  CHECK(std::vector<std::size_t>(a.begin(), a.end()) == std::vector<std::size_t>(b.begin(), b.end()));
  CHECK(a[1] > 0);
  CHECK(a[1] < a[2]);
  {  // the two chunks weigh the same (1 per candidate, 11 per contact at the build) to one candidate
    const Sim& s = full->sim;
    const std::size_t n = s.size();
    const auto x0 = s.search().reference_positions();
    const auto t = touching(s, x0.data(), x0.data() + n, x0.data() + 2 * n);
    long w0 = 0, w1 = 0;
    for (std::size_t k = 0; k < t.size(); ++k) (k < a[1] ? w0 : w1) += t[k] != 0 ? 11 : 1;
    CAPTURE(w0);
    CAPTURE(w1);
    CHECK(std::labs(w0 - w1) <= 22);
    CHECK(std::count(t.begin(), t.end(), 1) > 0);
  }
  advance(*full, stop + 200);
  advance(*resumed, stop + 200);
  CHECK(same_bits(resumed->sim.particles(), full->sim.particles()));
}
