#!/usr/bin/env bash
# Static analysis of the batched pair kernel with llvm-mca (Debian package llvm-14): compiles
# one batch (evaluate_pairs + accumulate_batch, flattened) and the packed pair of batches
# (evaluate_pairs_packed<true, 2>) with g++ -O2 -march=native, strips the assembly to its
# straight-line body (branches and the rare scalar sqrt call dropped: an approximation) and
# prints llvm-mca's cycles per iteration, port-bound throughput and port pressure. Also times a
# dependent-add loop to estimate the clock (one add per cycle). Figures in bench/README.md
# ("What limits it").
#
# usage: bench/mca_pair_kernel.sh   (needs /usr/lib/llvm-14/bin/llvm-mca and an AVX-512 machine)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mca=/usr/lib/llvm-14/bin/llvm-mca
[[ -x $mca ]] || { echo "mca_pair_kernel: $mca not found (apt-get install -y llvm-14)" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/kern.cpp" <<'CPP'
#include <granule/granule.hpp>
#include <granule/simd/pair_kernel.hpp>
using namespace granule;
using M = Contact<Hertz, Mindlin, Cdt>;
[[gnu::flatten]] void one_batch(const M& model, const M::Params& p, const double* kin, const Index* ii,
                                const Index* jj, M::History* const* h, double* acc, double dt) {
  simd::BatchResult out;
  simd::evaluate_pairs<true>(model, p, kin, ii, jj, h, 8, dt, out);
  simd::accumulate_batch(acc, ii, jj, out, 8);
}
void two_batches(const M& model, const M::Params& p, const double* kin, const Index* ii, const Index* jj,
                 M::History* const* h, double dt, simd::BatchResult (&out)[2]) {
  simd::evaluate_pairs_packed<true, 2>(model, p, kin, ii, jj, h, dt, out);
}
CPP
g++ -O2 -march=native -std=gnu++20 -DNDEBUG -I "$here/../include" -isystem /usr/include/eigen3 -S \
  -o "$tmp/kern.s" "$tmp/kern.cpp"
body() {  # symbol prefix -> straight-line body
  awk -v s="$1" 'index($0, s) == 1 && /:$/ {f = 1; next} f && /\.cfi_endproc/ {f = 0} f' "$tmp/kern.s" |
    grep -v -E '^\s*\.|^\.L|^\s+(j[a-z]+|call)\s|vzeroupper'
}
for fn in _Z9one_batch _ZN7granule4simd21evaluate_pairs_packed; do
  body "$fn" > "$tmp/body.s"
  echo "== $fn ($(wc -l < "$tmp/body.s") instructions)"
  "$mca" -mcpu=sapphirerapids -iterations=100 -instruction-info=false -resource-pressure "$tmp/body.s" 2>/dev/null |
    sed -n '/^Iterations/,/^Block RThroughput/p;/Resource pressure per iteration/,+2p'
done
cat > "$tmp/freq.c" <<'C'
#include <stdio.h>
#include <time.h>
int main(void) {
  struct timespec a, b;
  clock_gettime(CLOCK_MONOTONIC, &a);
  unsigned long x = 0;
  for (unsigned long i = 0; i < 2000000000UL; ++i) __asm__ volatile("add $1, %0" : "+r"(x));
  clock_gettime(CLOCK_MONOTONIC, &b);
  const double t = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
  printf("clock estimate: %.2f GHz (a dependent add per cycle)\n", 2.0 / t);
  return 0;
}
C
gcc -O2 -o "$tmp/freq" "$tmp/freq.c" && "$tmp/freq"
