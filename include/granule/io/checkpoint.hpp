// SPDX-License-Identifier: MIT
#pragma once
// Checkpoint/restart of a whole Simulation: everything the next step depends on, so that a run
// stopped and restarted ends bit for bit where the uninterrupted run ends (same build, same
// thread count).
//
// File format (little-endian host layout; version 2, which added the named pair properties):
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
#include <granule/core/concepts.hpp>
#include <granule/sim/simulation.hpp>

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

inline constexpr std::uint32_t checkpoint_format_version = 2;  // 2: PairProperties::extra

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

class ByteWriter;
class ByteReader;

/// A contact model's History is checkpointed when it serialises itself (SelfSerialisingHistory:
/// write_state/read_state), or bytewise when it is trivially copyable or a State<double> of
/// numbers (BatchedContactModel's layout check, core/concepts.hpp).
template <class M>
constexpr bool history_storable() {
  using H = typename M::History;
  if constexpr (SelfSerialisingHistory<H, ByteWriter, ByteReader>) return true;
  else if constexpr (std::is_trivially_copyable_v<H>) return true;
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

/// The two directions of one visitor: ar.value(x) and ar.vector(v) write x (WriteArchive) or
/// read it back into x (ReadArchive).
struct WriteArchive {
  static constexpr bool reading = false;
  ByteWriter& w;
  template <Bitwise T>
  void value(T& v) { w.put(v); }
  template <class V>
  void vector(V& v) { w.put_vector(v); }
};
struct ReadArchive {
  static constexpr bool reading = true;
  ByteReader& r;
  template <Bitwise T>
  void value(T& v) { r.get(v); }
  template <class V>
  void vector(V& v) { r.get_vector(v); }
};

/// Writes the whole state of a simulation, or reads it back into a simulation built the same
/// way: one function for both directions (serialize), so the two cannot drift apart; what only
/// reading does (checks that the restored state is one the library could have produced) is
/// marked `if constexpr (Ar::reading)`.
struct SimulationAccess {
  template <class Sim>
  static void write(ByteWriter& w, Sim& s) {
    WriteArchive ar{w};
    serialize(ar, s);
  }
  template <class Sim>
  static void read(ByteReader& r, Sim& s) {
    ReadArchive ar{r};
    serialize(ar, s);
  }

  template <class Ar, class Sim>
  static void serialize(Ar& ar, Sim& s) {
    static_assert(history_storable<typename Sim::model_type>(),
                  "a checkpoint stores contact histories bytewise: the model's History must be "
                  "trivially copyable or a `template <class T> struct State` of numbers of T (T, Vec3T<T>) "
                  "with History = State<double>; one holding heap data (std::vector, pointers) needs its own "
                  "`write_state(W&) const` and `read_state(R&)`");
    static_assert(CheckpointablePolicy<typename Sim::search_type, ByteWriter, ByteReader>,
                  "this NeighbourSearch has no write_state/read_state");
    auto& st = s.st_;
    ar.value(st.time);
    ar.value(st.time_offset);
    ar.value(st.steps);
    ar.value(st.next_id);
    ar.value(st.pair_contacts);
    ar.value(st.wall_contacts);
    ar.value(s.cfg_.dt);
    ar.value(s.cfg_.gravity);
    std::uint8_t flags = st.flags();
    ar.value(flags);
    std::uint8_t has_domain = st.has_domain ? 1 : 0;
    ar.value(has_domain);
    st.has_domain = has_domain != 0;
    ar.value(st.domain);
    ar.vector(st.lost);
    if constexpr (Ar::reading) check_materials(ar.r, st.materials);
    else write_materials(ar.w, st.materials);
    // particles, in their current order
    std::uint64_t n = st.particles.size();
    ar.value(n);
    if constexpr (Ar::reading) {
      if (n > ar.r.remaining() / 8) throw CheckpointError("checkpoint: truncated (particle count)");
      st.particles.resize(static_cast<std::size_t>(n));
      st.particles.for_each_field([&](auto& f) { read_field(ar.r, f); });
      restore_index(st.particles, st.materials.size(), st.next_id);
    } else {
      st.particles.for_each_field([&](auto& f) { write_field(ar.w, f); });
    }
    // walls: material (checked), enabled flag, state
    s.walls_.for_each([&](const auto& wall_c, WallId id, std::uint32_t material, bool enabled) {
      auto& wall = const_cast<std::remove_cvref_t<decltype(wall_c)>&>(wall_c);
      std::uint32_t m = material;
      ar.value(m);
      if (m != material)
        throw CheckpointError("checkpoint: wall " + std::to_string(to_underlying(id)) +
                              " has another material than in the checkpoint");
      std::uint8_t on = enabled ? 1 : 0;
      ar.value(on);
      if constexpr (Ar::reading) s.walls_.set_enabled(id, on != 0);
      wall_state(ar, wall);
    });
    // contact histories
    if constexpr (Ar::reading) st.pair_histories.read_state(ar.r);
    else st.pair_histories.write_state(ar.w);
    auto we = st.wall_histories.entries();
    using History = typename Sim::History;
    if constexpr (SelfSerialisingHistory<History, ByteWriter, ByteReader>) {
      std::uint64_t count = we.size();
      ar.value(count);
      if constexpr (Ar::reading) {
        if (count > ar.r.remaining()) throw CheckpointError("checkpoint: truncated (wall contact count)");
        we.assign(static_cast<std::size_t>(count), {});
      }
      for (auto& e : we) {
        ar.value(e.slot);
        ar.value(e.particle);
        ar.value(e.key);
        if constexpr (Ar::reading) e.history.read_state(ar.r);
        else e.history.write_state(ar.w);
      }
    } else {
      ar.vector(we);
    }
    if constexpr (Ar::reading) {
      for (const auto& e : we)
        if (e.particle >= st.particles.size()) throw CheckpointError("checkpoint: wall contact of an unknown particle");
      st.wall_histories.restore(std::move(we));
    }
    // neighbour search
    if constexpr (Ar::reading) s.search_.read_state(ar.r);
    else s.search_.write_state(ar.w);
    if constexpr (Ar::reading) {
      st.set_flags(flags);
      s.after_restore();
      if (st.pair_histories.size() != s.search_.pairs().size())
        throw CheckpointError("checkpoint: contact histories do not match the neighbour list");
      for (const PairIndex& p : s.search_.pairs())
        if (p.i >= st.particles.size() || p.j >= st.particles.size() || p.i == p.j)
          throw CheckpointError("checkpoint: neighbour list refers to unknown particles");
    }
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
  /// Checks restored particles and rebuilds the id -> index map.
  static void restore_index(ParticleStore& ps, std::size_t materials, std::uint64_t next_id) {
    validate_particles(ps, materials);
    std::uint64_t id_bound = 0;
    for (std::size_t i = 0; i < ps.size(); ++i) {
      if (ps.id[i] >= next_id || ps.id[i] >= invalid_index) throw CheckpointError("checkpoint: particle id out of range");
      id_bound = std::max<std::uint64_t>(id_bound, ps.id[i] + 1);
    }
    // the id -> index map is dense in ids: refuse ids far sparser than any run produces (ids
    // are handed out consecutively; removals leave gaps), rather than allocate gigabytes
    if (id_bound > 16 * ps.size() + (1u << 20))
      throw CheckpointError("checkpoint: particle ids too sparse (largest id " + std::to_string(id_bound - 1) +
                            " for " + std::to_string(ps.size()) + " particles)");
    ps.rebuild_index(static_cast<std::size_t>(id_bound));
    for (std::size_t i = 0; i < ps.size(); ++i)
      if (ps.index_of(ParticleId{ps.id[i]}) != i)
        throw CheckpointError("checkpoint: duplicate particle id " + std::to_string(ps.id[i]));
  }
  template <class Ar, class W>
  static void wall_state(Ar& ar, W& wall) {
    static_assert(CheckpointablePolicy<W, ByteWriter, ByteReader> || StorableBytes<W>,
                  "a wall type is checkpointed bytewise only when it is trivially copyable or declares "
                  "`static constexpr bool bitwise = true` (it holds only numbers and fixed-size Eigen "
                  "vectors); a wall with heap data (std::vector, pointers) provides write_state/read_state");
    if constexpr (CheckpointablePolicy<W, ByteWriter, ByteReader>) {
      if constexpr (Ar::reading) wall.read_state(ar.r);
      else wall.write_state(ar.w);
    } else {
      ar.value(wall);
    }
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
