#!/usr/bin/env bash
# Builds the benchmarks, runs the Google Benchmark suite once (all timings in one run on this
# machine), then writes results/benchmarks.md, results/bench_*.csv and the figures.
#   bash scripts/run_benchmarks.sh                 # everything (~2 min on 2 cores, plus the build)
#   BENCH_FILTER='^hover' bash scripts/run_benchmarks.sh   # a subset (regex on benchmark names)
#   SKIP_BUILD=1 / SKIP_RUN=1 (reuse results/bench_raw.json) / NO_ACCURACY=1
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
results="$root/results"
mkdir -p "$results"

if [[ -z "${SKIP_BUILD:-}" ]]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j"$(nproc)" --target rotorsens_bench rotorsens_bench_summary
fi

echo "machine: $(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -1), nproc $(nproc)"
if [[ -z "${SKIP_RUN:-}" ]]; then
  "$build/bench/rotorsens_bench" \
    --benchmark_filter="${BENCH_FILTER:-.}" \
    --benchmark_out="$results/bench_raw.json" --benchmark_out_format=json
fi

"$build/bench/rotorsens_bench_summary" "$results" "$results/bench_raw.json" ${NO_ACCURACY:+--no-accuracy}

if command -v gnuplot >/dev/null; then
  (cd "$results" && gnuplot "$root/scripts/plot_benchmarks.gp")
else
  echo "gnuplot not found: figures not regenerated" >&2
fi
echo "wrote $results/benchmarks.md"
