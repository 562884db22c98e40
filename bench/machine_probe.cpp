// SPDX-License-Identifier: MIT
// What the memory of the machine does, for reading the benchmarks' cost growth with N:
// one core's dependent-load latency (a random cyclic chase of cache lines) and its triad
// bandwidth (a[i] = b[i] + s c[i]) against the working-set size, and the rate of dependent
// integer adds (about the clock, one add per cycle). Figures in bench/README.md.
//
// usage: machine_probe [--max-mib M]   (working sets from 32 KiB to M MiB, default 256)
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double dependent_adds_per_second() {
  constexpr long n = 1'000'000'000;
  long x = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < n; ++k) {
#if defined(__x86_64__) || defined(__i386__)
    asm volatile("add $1, %0" : "+r"(x));
#else
    x += 1;
    asm volatile("" : "+r"(x));
#endif
  }
  return static_cast<double>(n) / seconds_since(t0);
}

/// ns per load of a random cyclic chase through `bytes` of cache lines.
double chase_ns(std::size_t bytes) {
  const std::size_t lines = std::max<std::size_t>(2, bytes / 64);
  std::vector<std::uint32_t> order(lines);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin() + 1, order.end(), std::mt19937(1));
  std::vector<std::uint32_t> next(lines * 16);  // one entry per 64-byte line
  for (std::size_t q = 0; q < lines; ++q) next[16 * order[q]] = 16 * order[(q + 1) % lines];
  constexpr std::size_t steps = 20'000'000;
  std::uint32_t c = 0;
  for (std::size_t k = 0; k < lines; ++k) c = next[c];  // warm
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < steps; ++k) c = next[c];
  const double t = seconds_since(t0);
  if (c == 0xffffffffu) std::puts("");  // keep the chase
  return t / static_cast<double>(steps) * 1e9;
}

/// GB/s of a[i] = b[i] + s c[i] over three arrays of `bytes` in all.
double triad_gbs(std::size_t bytes) {
  const std::size_t n = std::max<std::size_t>(64, bytes / 24);
  std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 3.0);
  const std::size_t reps = std::max<std::size_t>(3, static_cast<std::size_t>(4e9 / (24.0 * n)));
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t r = 0; r < reps; ++r) {
    for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + 1.0001 * c[i];
    asm volatile("" : : "r"(a.data()) : "memory");
  }
  return 24.0 * static_cast<double>(n * reps) / seconds_since(t0) * 1e-9;
}
}  // namespace

int main(int argc, char** argv) {
  std::size_t max_mib = 256;
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--max-mib") == 0 && a + 1 < argc) {
      max_mib = static_cast<std::size_t>(std::atol(argv[++a]));
    } else {
      std::fprintf(stderr, "usage: machine_probe [--max-mib M]\n");
      return 2;
    }
  }
  std::printf("dependent adds: %.2f G/s (about the clock)\n", dependent_adds_per_second() * 1e-9);
  std::printf("%12s %14s %14s\n", "working set", "latency [ns]", "triad [GB/s]");
  for (std::size_t kib = 32; kib <= max_mib * 1024; kib *= 2) {
    const std::size_t bytes = kib * 1024;
    std::printf("%9zu KiB %14.1f %14.1f\n", kib, chase_ns(bytes), triad_gbs(bytes));
  }
}
