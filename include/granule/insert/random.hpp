// SPDX-License-Identifier: MIT
#pragma once
// Uniform numbers for the insertion tools (insert/): one 64-bit draw of std::mt19937_64 mapped to
// [0, 1) as u = double(x) * 2^-64, a value that rounds to 1 replaced by the largest double below
// 1. What is relied on:
//  - std::mt19937_64 and its seeding by one integer are specified bit for bit by the standard
//    ([rand.eng.mers], [rand.predef]: its 10000th output is 9981545732273789042), so its output
//    sequence is the same with every standard library;
//  - the conversion of a 64-bit integer to double rounds to nearest (IEEE 754 default mode);
//  - nothing of std::uniform_real_distribution or std::generate_canonical, whose algorithms the
//    standard leaves to the implementation (libc++ and MSVC compute them otherwise).
// The value is the one libstdc++ (GCC 12, bits/random.tcc) computes for
// std::generate_canonical<double, 53>(mt19937_64) (a single draw, sum / 2^64, nextafter(1, 0) when
// it reaches 1), and uniform(g, a, b) = u * (b - a) + a is libstdc++'s
// std::uniform_real_distribution<double>(a, b)(g): code that drew with those on GCC draws the
// same numbers with these, on any library.
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace granule::insert {

/// The engine of every insertion tool (seeded explicitly by the caller).
using Engine = std::mt19937_64;

/// u in [0, 1) from one draw of a 64-bit engine (see the header comment).
template <class G>
double uniform01(G& g) {
  static_assert(G::min() == 0 && G::max() == std::numeric_limits<std::uint64_t>::max(),
                "uniform01 needs an engine with a full 64-bit range (std::mt19937_64)");
  const double u = static_cast<double>(g()) * 0x1p-64;
  return u < 1.0 ? u : std::nextafter(1.0, 0.0);
}

/// u in [a, b): uniform01(g) * (b - a) + a.
template <class G>
double uniform(G& g, double a, double b) {
  return uniform01(g) * (b - a) + a;
}

/// u in (0, 1): uniform01 redrawn while it is 0 (probability 2^-64 per draw), for the inverse
/// transforms of distributions without a smallest diameter.
template <class G>
double uniform_open01(G& g) {
  double u = uniform01(g);
  while (u == 0.0) u = uniform01(g);
  return u;
}

/// The seed of the size stream derived from a user's seed (the golden-ratio constant of
/// SplitMix64): sizes and positions drawn from separate engines, so that the sizes do not depend
/// on how many placement attempts were made.
inline constexpr std::uint64_t size_stream(std::uint64_t seed) { return seed ^ 0x9e3779b97f4a7c15ull; }

}  // namespace granule::insert
