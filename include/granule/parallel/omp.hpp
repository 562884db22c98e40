// SPDX-License-Identifier: MIT
#pragma once
// Optional OpenMP: thread counts and worksharing pragmas that compile to nothing (and to a
// single-threaded run) when the translation unit is built without OpenMP. Loops marked with
// GRANULE_OMP_FOR are orphaned worksharing loops: inside a parallel region they split the
// iterations over the team (static schedule, so a given thread count always gives the same
// split), outside one the calling thread runs them all. GRANULE_SIMD marks a loop for
// vectorisation only (no worksharing); GRANULE_SIMD_MAX(a, b) one that also reduces a and b by max.
#if defined(_OPENMP)
#include <omp.h>
#define GRANULE_PRAGMA(x) _Pragma(#x)
#define GRANULE_OMP_FOR GRANULE_PRAGMA(omp for schedule(static))
#define GRANULE_OMP_BARRIER GRANULE_PRAGMA(omp barrier)
#define GRANULE_SIMD GRANULE_PRAGMA(omp simd)
#define GRANULE_SIMD_MAX(a, b) GRANULE_PRAGMA(omp simd reduction(max : a, b))
#else
#define GRANULE_OMP_FOR
#define GRANULE_OMP_BARRIER
#define GRANULE_SIMD _Pragma("GCC ivdep")
#define GRANULE_SIMD_MAX(a, b)
#endif

#include <cstddef>

namespace granule::parallel {

/// True when the library was compiled with OpenMP.
inline constexpr bool has_openmp =
#if defined(_OPENMP)
    true;
#else
    false;
#endif

/// Threads a request means: 0 = every available thread, n > 0 = n; always 1 without OpenMP.
inline int resolve_threads(int requested) {
#if defined(_OPENMP)
  if (requested <= 0) return omp_get_max_threads();
  return requested;
#else
  (void)requested;
  return 1;
#endif
}

/// This thread's number in the current team (0 outside a parallel region or without OpenMP).
inline int thread_id() {
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// Runs body(thread, threads) on `threads` threads (one parallel region), or directly on the
/// calling thread when threads == 1 or OpenMP is off. Worksharing inside body (GRANULE_OMP_FOR,
/// GRANULE_OMP_BARRIER) binds to this region.
template <class F>
void run(int threads, F&& body) {
#if defined(_OPENMP)
  if (threads > 1) {
#pragma omp parallel num_threads(threads)
    body(omp_get_thread_num(), omp_get_num_threads());
    return;
  }
#else
  (void)threads;  // single-threaded build
#endif
  body(0, 1);
}

/// [begin, end) of part t of n equal contiguous parts of [0, count).
struct Range {
  std::size_t begin, end;
};
inline Range split(std::size_t count, int t, int n) {
  const std::size_t nn = static_cast<std::size_t>(n), tt = static_cast<std::size_t>(t);
  return {count * tt / nn, count * (tt + 1) / nn};
}

}  // namespace granule::parallel
