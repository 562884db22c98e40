// SPDX-License-Identifier: MIT
#pragma once
// What a Hall checkpoint is bound to: the validated inputs (the case after preset, case file and
// --set; every key but threads), the build's arithmetic (SIMD architecture, fast-math, FMA,
// compiler) and the thread count. A resumed run continues bit for bit only when all three are
// the same, so --resume compares them before it touches anything and names what differs.
// Where it is stored: at the end of the checkpoint's user section (the library's format keeps a
// user section for the application), after the run state:
//   user section = run state (run_state.hpp) | binding | u64 binding size | "HALLBND1"
// so the binding sits just before the library's trailing checksum and can be read from the
// file's tail without restoring a simulation (read_binding).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <granule/granule.hpp>
#include <granule/io/checkpoint.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "case_file.hpp"

namespace hall {

struct RunBinding {
  std::string inputs;      ///< the validated case as compact JSON, without threads
  std::string digest;      ///< FNV-1a 64 of `inputs`, hex
  std::string arithmetic;  ///< build_arithmetic()
  std::int64_t threads = 1;
};

inline constexpr char kBindingMagic[8] = {'H', 'A', 'L', 'L', 'B', 'N', 'D', '1'};

/// What of the build changes the numbers a run produces: the SIMD architecture the kernels were
/// compiled for, fast-math, hardware FMA contraction, and the compiler.
inline std::string build_arithmetic() {
  std::string s = std::string("simd ") + xsimd::batch<double>::arch_type::name();
#if defined(__FAST_MATH__)
  s += "; fast-math on";
#else
  s += "; fast-math off";
#endif
#if defined(__FMA__)
  s += "; fma on";
#else
  s += "; fma off";
#endif
#if defined(GRANULE_NO_HW_GATHER)
  s += "; no hardware gather";
#endif
#if defined(__VERSION__)
  s += "; compiler " __VERSION__;
#endif
  return s;
}

inline std::string hex_digest(const std::string& text) {
  const std::uint64_t h = granule::detail::fnv1a64(
      std::span<const std::byte>(reinterpret_cast<const std::byte*>(text.data()), text.size()));
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

/// The binding of a run of case `c` in this build.
inline RunBinding make_binding(const HallCase& c) {
  nlohmann::json j = to_json(c);
  j.erase("threads");
  RunBinding b;
  b.inputs = j.dump();
  b.digest = hex_digest(b.inputs);
  b.arithmetic = build_arithmetic();
  b.threads = c.threads;
  return b;
}

/// Appends the binding (and its size and magic) to a user section.
inline void append_binding(std::vector<std::byte>& user, const RunBinding& b) {
  granule::CheckpointWriter w;
  w.put_string(b.inputs);
  w.put_string(b.digest);
  w.put_string(b.arithmetic);
  w.put(b.threads);
  const std::uint64_t n = w.bytes().size();
  w.put(n);
  auto& bytes = w.bytes();
  const auto* m = reinterpret_cast<const std::byte*>(kBindingMagic);
  bytes.insert(bytes.end(), m, m + 8);
  user.insert(user.end(), bytes.begin(), bytes.end());
}

namespace detail {
/// Parses a binding from its bytes; nullopt when they are not one.
inline std::optional<RunBinding> parse_binding(std::span<const std::byte> bytes) {
  try {
    granule::CheckpointReader r(bytes);
    RunBinding b;
    b.inputs = r.get_string();
    b.digest = r.get_string();
    b.arithmetic = r.get_string();
    b.threads = r.get<std::int64_t>();
    if (r.remaining() != 0) return std::nullopt;
    return b;
  } catch (const granule::CheckpointError&) {
    return std::nullopt;
  }
}
}  // namespace detail

/// Splits a user section into the run state's bytes and the binding (nullopt: none there).
inline std::pair<std::span<const std::byte>, std::optional<RunBinding>> split_binding(
    std::span<const std::byte> user) {
  if (user.size() < 16 || std::memcmp(user.data() + user.size() - 8, kBindingMagic, 8) != 0)
    return {user, std::nullopt};
  std::uint64_t n = 0;
  std::memcpy(&n, user.data() + user.size() - 16, 8);
  if (n > user.size() - 16) return {user, std::nullopt};
  const std::size_t start = user.size() - 16 - static_cast<std::size_t>(n);
  return {user.first(start), detail::parse_binding(user.subspan(start, static_cast<std::size_t>(n)))};
}

/// The binding of the checkpoint file at `path`, read from its tail (the library's 8-byte
/// checksum follows the user section). Throws granule::CheckpointError when the file cannot be
/// read or holds no binding (not written by this version of hall_flow).
inline RunBinding read_binding(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw granule::CheckpointError("checkpoint: cannot open " + path);
  auto fail = [&](const std::string& why) {
    std::fclose(f);
    throw granule::CheckpointError("checkpoint " + path + ": " + why);
  };
  if (std::fseek(f, 0, SEEK_END) != 0) fail("cannot seek");
  const long size = std::ftell(f);
  if (size < 32) fail("too short to be a checkpoint");
  unsigned char tail[16];
  if (std::fseek(f, size - 24, SEEK_SET) != 0 || std::fread(tail, 1, 16, f) != 16)
    fail("cannot read its end");
  if (std::memcmp(tail + 8, kBindingMagic, 8) != 0)
    fail("holds no record of the inputs and build that wrote it (not written by this version of "
         "hall_flow); start a fresh run");
  std::uint64_t n = 0;
  std::memcpy(&n, tail, 8);
  if (n > static_cast<std::uint64_t>(size) - 24 || n > (64u << 20)) fail("corrupted (run binding size)");
  std::vector<std::byte> bytes(static_cast<std::size_t>(n));
  if (std::fseek(f, size - 24 - static_cast<long>(n), SEEK_SET) != 0 ||
      std::fread(bytes.data(), 1, bytes.size(), f) != bytes.size())
    fail("cannot read its run binding");
  std::fclose(f);
  auto b = detail::parse_binding(bytes);
  if (!b) throw granule::CheckpointError("checkpoint " + path + ": corrupted (run binding)");
  return *b;
}

/// Empty when a run bound to `now` may continue from a checkpoint bound to `stored`; else one
/// line naming what differs. A different thread count is accepted only with accept_threads.
inline std::string binding_mismatch(const RunBinding& stored, const RunBinding& now,
                                    bool accept_threads) {
  if (stored.digest != now.digest || stored.inputs != now.inputs) {
    std::string keys;
    int listed = 0;
    if (json_depth_error(stored.inputs).empty()) {
      const auto a = nlohmann::json::parse(stored.inputs, nullptr, false);
      const auto b = nlohmann::json::parse(now.inputs, nullptr, false);
      if (a.is_object() && b.is_object()) {
        for (const auto& [k, v] : b.items()) {
          if (a.contains(k) && a[k] == v) continue;
          if (++listed > 4) continue;
          keys += (keys.empty() ? "" : ", ") + k + " (checkpoint " +
                  (a.contains(k) ? ::hall::detail::json_text(a[k]) : std::string("absent")) +
                  ", now " + ::hall::detail::json_text(v) + ")";
        }
        for (const auto& [k, v] : a.items())
          if (!b.contains(k) && ++listed <= 4) keys += (keys.empty() ? "" : ", ") + k + " (absent now)";
      }
    }
    if (listed > 4) keys += " and " + std::to_string(listed - 4) + " more";
    return "the inputs differ from those that wrote the checkpoint (digest " + stored.digest +
           ", now " + now.digest + ")" + (keys.empty() ? std::string() : ": " + keys);
  }
  if (stored.arithmetic != now.arithmetic)
    return "the checkpoint was written by a build with other arithmetic ('" + stored.arithmetic +
           "'; this build: '" + now.arithmetic + "'): the resumed run would not continue bit for bit";
  if (stored.threads != now.threads && !accept_threads)
    return "the checkpoint was written with threads = " + std::to_string(stored.threads) +
           ", this run asks for " + std::to_string(now.threads) +
           ": another thread count sums the forces in another order, so the run would not end bit "
           "for bit where the uninterrupted run ends; give --threads " +
           std::to_string(stored.threads) + ", or --accept-thread-change to continue anyway";
  return {};
}

}  // namespace hall
