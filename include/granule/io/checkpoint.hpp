// SPDX-License-Identifier: MIT
#pragma once
// Checkpoint/restart of a whole Simulation: everything the next step depends on, so that a run
// stopped and restarted ends bit for bit where the uninterrupted run ends (same build, same
// thread count).
//
// File format (little-endian host layout; version 1):
//   magic "GRNLCKPT" | u32 format version | u32 sizeof(double) | string "double"
//   | string model | string integrator | string search | string walls | u64 particles | u64 walls
//   | u64 payload size | payload | u64 FNV-1a 64 checksum of everything before it
// Payload: clock and flags, materials and pair properties (checked against the loading
// simulation's), every particle field in storage order, wall enabled flags and wall states,
// pair and wall contact histories, the neighbour search's state, then a user section (bytes an
// application adds: its own phase, counters, random generator state).
// Files are written atomically: to PATH.tmp, flushed and fsync'ed, then renamed over PATH, so a
// kill during the write leaves the previous checkpoint intact. A truncated, corrupted or
// mismatched file is refused with a CheckpointError saying what is wrong.
// History and wall types are stored bitwise: they must be standard-layout and hold no pointers
// (plain numbers and fixed-size Eigen vectors, as every stock law's History); a wall holding
// heap data (a mesh) provides write_state/read_state, or is stored by its enabled flag only.
#include <granule/core/error.hpp>
#include <granule/core/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <typeinfo>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

namespace granule {

/// A checkpoint that cannot be written or read.
class CheckpointError : public Error {
 public:
  using Error::Error;
};

inline constexpr std::uint32_t checkpoint_format_version = 1;

namespace detail {

inline std::uint64_t fnv1a64(std::span<const std::byte> bytes, std::uint64_t h = 14695981039346656037ull) {
  for (std::byte b : bytes) {
    h ^= static_cast<std::uint64_t>(b);
    h *= 1099511628211ull;
  }
  return h;
}

template <class T>
concept Bitwise = std::is_standard_layout_v<T> && !std::is_pointer_v<T>;

/// A type whose bytes are its whole value: trivially copyable, or declared so (`static constexpr
/// bool bitwise = true`: only numbers and fixed-size Eigen vectors, which are not trivially
/// copyable in Eigen 3.4). A std::vector or a pointer member makes neither true.
template <class T>
concept StorableBytes = Bitwise<T> && (std::is_trivially_copyable_v<T> || requires { requires T::bitwise; });

/// A contact model's History is stored bytewise when it is trivially copyable or a State<double>
/// of numbers (BatchedContactModel's layout check, core/concepts.hpp).
template <class M>
constexpr bool history_storable() {
  using H = typename M::History;
  if constexpr (std::is_trivially_copyable_v<H>) return true;
  else if constexpr (requires { typename M::template State<double>; }) return state_is_numbers<M>();
  else return false;
}

/// Appends values to a byte buffer.
class ByteWriter {
 public:
  template <Bitwise T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const std::byte*>(&v);
    buf_.insert(buf_.end(), p, p + sizeof(T));
  }
  template <Bitwise T>
  void put_array(const T* data, std::size_t n) {
    put<std::uint64_t>(n);
    if (n == 0) return;
    const auto* p = reinterpret_cast<const std::byte*>(data);
    buf_.insert(buf_.end(), p, p + n * sizeof(T));
  }
  template <Bitwise T, class A>
  void put_vector(const std::vector<T, A>& v) {
    put_array(v.data(), v.size());
  }
  void put_string(std::string_view s) { put_array(s.data(), s.size()); }
  std::vector<std::byte>& bytes() { return buf_; }

 private:
  std::vector<std::byte> buf_;
};

/// Reads values back, refusing to read past the end.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::byte> bytes) : bytes_(bytes) {}
  template <Bitwise T>
  void get(T& v) {
    need(sizeof(T), "value");
    std::memcpy(static_cast<void*>(&v), bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
  }
  template <Bitwise T>
  T get() {
    T v{};
    get(v);
    return v;
  }
  /// Reads an array of exactly `n` elements (the stored count must equal n).
  template <Bitwise T>
  void get_array(T* data, std::size_t n, const char* what) {
    const auto stored = get<std::uint64_t>();
    if (stored != n)
      throw CheckpointError(std::string("checkpoint: ") + what + " has " + std::to_string(stored) +
                            " entries, expected " + std::to_string(n));
    if (n == 0) return;
    need(n * sizeof(T), what);
    std::memcpy(static_cast<void*>(data), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  template <Bitwise T, class A>
  void get_vector(std::vector<T, A>& v) {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / (sizeof(T) > 0 ? sizeof(T) : 1))
      throw CheckpointError("checkpoint: truncated (array longer than the file)");
    v.resize(n);
    if (n == 0) return;
    need(n * sizeof(T), "array");
    std::memcpy(static_cast<void*>(v.data()), bytes_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
  }
  std::string get_string() {
    std::vector<char> c;
    get_vector(c);
    return std::string(c.begin(), c.end());
  }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::span<const std::byte> rest() const { return bytes_.subspan(pos_); }
  void skip(std::size_t n) {
    need(n, "section");
    pos_ += n;
  }

 private:
  void need(std::size_t n, const char* what) const {
    if (n > bytes_.size() - pos_)
      throw CheckpointError(std::string("checkpoint: truncated while reading ") + what);
  }
  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
};

template <class T>
std::string policy_name() {
  if constexpr (requires { std::string(T::name()); })
    return std::string(T::name()) + " [" + typeid(T).name() + "]";
  else if constexpr (requires { std::string(T::name); })
    return std::string(T::name) + " [" + typeid(T).name() + "]";
  else
    return typeid(T).name();
}

inline void write_field(ByteWriter& w, const Field3& f) {
  for (int k = 0; k < 3; ++k) w.put_array(f.col(k), f.size());
}
template <class T>
void write_field(ByteWriter& w, const Field1<T>& f) {
  w.put_array(f.data(), f.size());
}
inline void read_field(ByteReader& r, Field3& f) {
  for (int k = 0; k < 3; ++k) r.get_array(f.col(k), f.size(), "particle field");
}
template <class T>
void read_field(ByteReader& r, Field1<T>& f) {
  r.get_array(f.data(), f.size(), "particle field");
}

/// Writes the whole state of a simulation; reads it back into a simulation built the same way.
struct SimulationAccess {
  template <class Sim>
  static void write(ByteWriter& w, Sim& s) {
    static_assert(history_storable<typename Sim::model_type>(),
                  "a checkpoint stores contact histories bytewise: the model's History must be "
                  "trivially copyable or a `template <class T> struct State` of numbers of T (T, Vec3T<T>) "
                  "with History = State<double>; one holding heap data (std::vector, pointers) cannot be "
                  "checkpointed");
    w.put(s.time_);
    w.put(s.time_offset_);
    w.put(s.steps_);
    w.put(s.next_id_);
    w.put(s.pair_contacts_);
    w.put(s.wall_contacts_);
    w.put(s.cfg_.dt);
    w.put(s.cfg_.gravity);
    const std::uint8_t flags = (s.params_dirty_ ? 1 : 0) | (s.needs_setup_ ? 2 : 0) |
                               (s.dt_checked_ ? 4 : 0) | (s.warned_ ? 8 : 0);
    w.put(flags);
    w.put<std::uint8_t>(s.has_domain_ ? 1 : 0);
    w.put(s.domain_);
    w.put_vector(s.lost_);
    write_materials(w, s.materials_);
    // particles, in their current order
    w.put<std::uint64_t>(s.ps_.size());
    s.ps_.for_each_field([&](auto& f) { write_field(w, f); });
    // walls
    s.walls_.for_each([&](const auto& wall, WallId, std::uint32_t material, bool enabled) {
      w.put(material);
      w.put<std::uint8_t>(enabled ? 1 : 0);
      write_wall(w, wall);
    });
    // contact histories
    s.pair_hist_.write_state(w);
    w.put_vector(s.wall_hist_.entries());
    // neighbour search
    if constexpr (requires { s.search_.write_state(w); })
      s.search_.write_state(w);
    else
      static_assert(sizeof(Sim) == 0, "this NeighbourSearch has no write_state/read_state");
  }

  template <class Sim>
  static void read(ByteReader& r, Sim& s) {
    r.get(s.time_);
    r.get(s.time_offset_);
    r.get(s.steps_);
    r.get(s.next_id_);
    r.get(s.pair_contacts_);
    r.get(s.wall_contacts_);
    r.get(s.cfg_.dt);
    r.get(s.cfg_.gravity);
    const auto flags = r.get<std::uint8_t>();
    s.has_domain_ = r.get<std::uint8_t>() != 0;
    r.get(s.domain_);
    r.get_vector(s.lost_);
    check_materials(r, s.materials_);
    const auto n = r.get<std::uint64_t>();
    if (n > r.remaining() / 8) throw CheckpointError("checkpoint: truncated (particle count)");
    s.ps_.resize(static_cast<std::size_t>(n));
    s.ps_.for_each_field([&](auto& f) { read_field(r, f); });
    validate_particles(s.ps_, s.materials_.size());
    std::uint64_t id_bound = 0;
    for (std::size_t i = 0; i < s.ps_.size(); ++i) {
      if (s.ps_.id[i] >= s.next_id_ || s.ps_.id[i] >= invalid_index)
        throw CheckpointError("checkpoint: particle id out of range");
      id_bound = std::max<std::uint64_t>(id_bound, s.ps_.id[i] + 1);
    }
    // the id -> index map is dense in ids: refuse ids far sparser than any run produces (ids
    // are handed out consecutively; removals leave gaps), rather than allocate gigabytes
    if (id_bound > 16 * s.ps_.size() + (1u << 20))
      throw CheckpointError("checkpoint: particle ids too sparse (largest id " +
                            std::to_string(id_bound - 1) + " for " + std::to_string(s.ps_.size()) +
                            " particles)");
    s.ps_.rebuild_index(static_cast<std::size_t>(id_bound));
    for (std::size_t i = 0; i < s.ps_.size(); ++i)
      if (s.ps_.index_of(ParticleId{s.ps_.id[i]}) != i)
        throw CheckpointError("checkpoint: duplicate particle id " + std::to_string(s.ps_.id[i]));
    s.walls_.for_each([&](const auto& wall_c, WallId id, std::uint32_t material, bool) {
      auto& wall = const_cast<std::remove_cvref_t<decltype(wall_c)>&>(wall_c);
      if (r.get<std::uint32_t>() != material)
        throw CheckpointError("checkpoint: wall " + std::to_string(to_underlying(id)) +
                              " has another material than in the checkpoint");
      s.walls_.set_enabled(id, r.get<std::uint8_t>() != 0);
      read_wall(r, wall);
    });
    s.pair_hist_.read_state(r);
    std::vector<typename std::remove_cvref_t<decltype(s.wall_hist_.entries())>::value_type> we;
    r.get_vector(we);
    for (const auto& e : we)
      if (e.particle >= s.ps_.size()) throw CheckpointError("checkpoint: wall contact of an unknown particle");
    s.wall_hist_.restore(std::move(we));
    if constexpr (requires { s.search_.read_state(r); }) s.search_.read_state(r);
    s.params_dirty_ = true;  // the pair table is rebuilt from the (checked) materials
    s.chunks_stale_ = true;  // scratch of the force loop (thread chunks, near lists) is rebuilt
    s.near_stale_ = true;
    s.moved_ = s.near_moved_ = Sim::unbounded;  // displacement checks measure until the next builds
    s.needs_setup_ = (flags & 2) != 0;
    s.dt_checked_ = (flags & 4) != 0;
    s.warned_ = (flags & 8) != 0;
    if (!s.needs_setup_) {
      s.params_.build(s.materials_, s.model_);
      s.params_dirty_ = false;
    }
    if (s.pair_hist_.size() != s.search_.pairs().size())
      throw CheckpointError("checkpoint: contact histories do not match the neighbour list");
    for (const PairIndex& p : s.search_.pairs())
      if (p.i >= s.ps_.size() || p.j >= s.ps_.size() || p.i == p.j)
        throw CheckpointError("checkpoint: neighbour list refers to unknown particles");
  }

 private:
  /// A restored state must be one the library could have produced.
  static void validate_particles(const ParticleStore& ps, std::size_t materials) {
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const bool ok = ps.position.get(i).allFinite() && ps.velocity.get(i).allFinite() &&
                      ps.angular_velocity.get(i).allFinite() && ps.force.get(i).allFinite() &&
                      ps.torque.get(i).allFinite() && std::isfinite(ps.radius[i]) && ps.radius[i] > 0 &&
                      std::isfinite(ps.mass[i]) && ps.mass[i] > 0 && std::isfinite(ps.inv_mass[i]) &&
                      std::isfinite(ps.inv_inertia[i]) && ps.inv_inertia[i] > 0 &&
                      ps.material[i] < materials;
      if (!ok) throw CheckpointError("checkpoint: particle " + std::to_string(i) + " has an invalid state");
    }
  }
  static void write_materials(ByteWriter& w, const MaterialTable& m) {
    w.put<std::uint64_t>(m.size());
    for (std::uint32_t a = 0; a < m.size(); ++a) w.put(m.material(MaterialId{a}));
    for (std::uint32_t a = 0; a < m.size(); ++a)
      for (std::uint32_t b = 0; b < m.size(); ++b) {
        const auto& p = m.pair(MaterialId{a}, MaterialId{b});
        w.put<std::uint8_t>(p ? 1 : 0);
        w.put(p ? *p : PairProperties{});
      }
  }
  static void check_materials(ByteReader& r, const MaterialTable& m) {
    const auto n = r.get<std::uint64_t>();
    if (n != m.size())
      throw CheckpointError("checkpoint: " + std::to_string(n) + " materials stored, the simulation has " +
                            std::to_string(m.size()));
    auto same = [](const auto& x, const auto& y) { return std::memcmp(&x, &y, sizeof(x)) == 0; };
    for (std::uint32_t a = 0; a < n; ++a)
      if (!same(r.get<Material>(), m.material(MaterialId{a})))
        throw CheckpointError("checkpoint: material " + std::to_string(a) + " differs from the simulation's");
    for (std::uint32_t a = 0; a < n; ++a)
      for (std::uint32_t b = 0; b < n; ++b) {
        const bool set = r.get<std::uint8_t>() != 0;
        const auto stored = r.get<PairProperties>();
        const auto& p = m.pair(MaterialId{a}, MaterialId{b});
        if (set != p.has_value() || (set && !same(stored, *p)))
          throw CheckpointError("checkpoint: contact properties of material pair (" + std::to_string(a) +
                                ", " + std::to_string(b) + ") differ from the simulation's");
      }
  }
  template <class W>
  static void write_wall(ByteWriter& w, const W& wall) {
    static_assert(CheckpointablePolicy<W, ByteWriter, ByteReader> || StorableBytes<W>,
                  "a wall type is checkpointed bytewise only when it is trivially copyable or declares "
                  "`static constexpr bool bitwise = true` (it holds only numbers and fixed-size Eigen "
                  "vectors); a wall with heap data (std::vector, pointers) provides write_state/read_state");
    if constexpr (CheckpointablePolicy<W, ByteWriter, ByteReader>)
      wall.write_state(w);
    else
      w.put(wall);
  }
  template <class W>
  static void read_wall(ByteReader& r, W& wall) {
    if constexpr (CheckpointablePolicy<W, ByteWriter, ByteReader>)
      wall.read_state(r);
    else
      r.get(wall);
  }
};

template <class Sim>
void write_header(ByteWriter& w, const Sim& s, std::uint64_t payload_size) {
  w.put_array("GRNLCKPT", 8);
  w.put(checkpoint_format_version);
  w.put<std::uint32_t>(sizeof(double));
  w.put_string("double");
  w.put_string(policy_name<typename Sim::model_type>());
  w.put_string(policy_name<typename Sim::integrator_type>());
  w.put_string(policy_name<typename Sim::search_type>());
  w.put_string(policy_name<typename Sim::walls_type>());
  w.put<std::uint64_t>(s.size());
  w.put<std::uint64_t>(s.walls().size());
  w.put(payload_size);
}

}  // namespace detail

/// Byte writer/reader for an application's own section of a checkpoint (the `user` bytes):
/// put/get of standard-layout values, put_vector/get_vector, put_string/get_string.
using CheckpointWriter = detail::ByteWriter;
using CheckpointReader = detail::ByteReader;

/// Serialises the whole simulation state (plus `user` bytes) into a checkpoint image.
template <class Sim>
std::vector<std::byte> checkpoint_bytes(Sim& sim, std::span<const std::byte> user = {}) {
  detail::ByteWriter payload;
  detail::SimulationAccess::write(payload, sim);
  payload.put_array(user.data(), user.size());
  detail::ByteWriter out;
  detail::write_header(out, sim, payload.bytes().size());
  auto& bytes = out.bytes();
  bytes.insert(bytes.end(), payload.bytes().begin(), payload.bytes().end());
  const std::uint64_t sum = detail::fnv1a64(bytes);
  out.put(sum);
  return std::move(bytes);
}

/// Restores a checkpoint image into `sim`, which must have been set up the same way (same
/// policies, materials, pair properties and walls). Returns the user bytes.
template <class Sim>
std::vector<std::byte> restore_checkpoint_bytes(Sim& sim, std::span<const std::byte> bytes) {
  if (bytes.size() < 8 + 8) throw CheckpointError("checkpoint: file too short to be a checkpoint");
  detail::ByteReader head(bytes);
  char magic[8];
  head.get_array(magic, 8, "magic");
  if (std::memcmp(magic, "GRNLCKPT", 8) != 0) throw CheckpointError("checkpoint: not a granule checkpoint (bad magic)");
  const auto version = head.get<std::uint32_t>();
  if (version != checkpoint_format_version)
    throw CheckpointError("checkpoint: format version " + std::to_string(version) + ", this build reads " +
                          std::to_string(checkpoint_format_version));
  std::uint64_t stored_sum;
  std::memcpy(&stored_sum, bytes.data() + bytes.size() - 8, 8);
  if (detail::fnv1a64(bytes.first(bytes.size() - 8)) != stored_sum)
    throw CheckpointError("checkpoint: checksum mismatch (file truncated or corrupted)");
  if (head.get<std::uint32_t>() != sizeof(double) || head.get_string() != "double")
    throw CheckpointError("checkpoint: scalar type differs (written with another scalar type)");
  auto expect = [&](const std::string& want, const char* what) {
    const std::string got = head.get_string();
    if (got != want)
      throw CheckpointError(std::string("checkpoint: ") + what + " differs: file has '" + got +
                            "', this simulation uses '" + want + "'");
  };
  expect(detail::policy_name<typename Sim::model_type>(), "contact model");
  expect(detail::policy_name<typename Sim::integrator_type>(), "integrator");
  expect(detail::policy_name<typename Sim::search_type>(), "neighbour search");
  expect(detail::policy_name<typename Sim::walls_type>(), "wall set");
  head.get<std::uint64_t>();  // particle count (informational; the payload holds the real one)
  if (head.get<std::uint64_t>() != sim.walls().size())
    throw CheckpointError("checkpoint: wall count differs from the simulation's");
  const auto payload_size = head.get<std::uint64_t>();
  if (payload_size != head.remaining() - 8) throw CheckpointError("checkpoint: payload size mismatch");
  detail::ByteReader r(head.rest().first(payload_size));
  detail::SimulationAccess::read(r, sim);
  std::vector<std::byte> user;
  r.get_vector(user);
  return user;
}

/// Writes a checkpoint atomically (PATH.tmp, fsync, rename).
template <class Sim>
void save_checkpoint(const std::string& path, Sim& sim, std::span<const std::byte> user = {}) {
  const std::vector<std::byte> bytes = checkpoint_bytes(sim, user);
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw CheckpointError("checkpoint: cannot open " + tmp + " for writing");
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0;
#if defined(__unix__) || defined(__APPLE__)
  const bool synced = ok && ::fsync(::fileno(f)) == 0;
#else
  const bool synced = ok;
#endif
  std::fclose(f);
  if (!synced) {
    std::remove(tmp.c_str());
    throw CheckpointError("checkpoint: writing " + tmp + " failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw CheckpointError("checkpoint: cannot rename to " + path);
}

/// Reads a checkpoint file into `sim`; returns the user bytes.
template <class Sim>
std::vector<std::byte> load_checkpoint(const std::string& path, Sim& sim) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw CheckpointError("checkpoint: cannot open " + path);
  std::vector<std::byte> bytes;
  std::byte buf[1 << 16];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + got);
  std::fclose(f);
  return restore_checkpoint_bytes(sim, bytes);
}

}  // namespace granule
