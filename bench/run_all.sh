#!/usr/bin/env bash
# Every benchmark of docs/benchmarks.md in one run, and its tables: the JSON goes to out/bench/,
# the tables (bench/summarize.py) and start-up figures (bench/startup.py) to standard output.
# Run it on an idle machine, from a Release build in build/release (or BUILD=...).
#   bench/run_all.sh > out/bench/tables.md
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build/release}
out=out/bench
mkdir -p "$out"
interleaved=(--benchmark_enable_random_interleaving=true --benchmark_out_format=json)
"$build/bench/bench_raster" --benchmark_repetitions=5 "${interleaved[@]}" \
    --benchmark_out="$out/raster.json" >&2
"$build/bench/bench_integrator" --benchmark_repetitions=3 "${interleaved[@]}" \
    --benchmark_out="$out/integrator.json" >&2
"$build/bench/bench_light_directed" --benchmark_repetitions=3 --benchmark_min_time=0.2 \
    "${interleaved[@]}" --benchmark_out="$out/light_directed.json" >&2
"$build/bench/bench_mesh_load" --benchmark_repetitions=5 "${interleaved[@]}" \
    --benchmark_out="$out/mesh_load.json" >&2
echo "<!-- $(git rev-parse --short HEAD), $(date -u +%Y-%m-%dT%H:%M:%SZ) -->"
bench/summarize.py "$out/raster.json" "$out/integrator.json" "$out/light_directed.json" \
    "$out/mesh_load.json"
python3 bench/startup.py --build "$build" --rounds 15
python3 bench/renders.py --build "$build" --rounds 2
# Scale (issue 19): memory at any resolution, crops and 2 ranks against 2 threads (needs
# mpirun), then the model of many ranks.
if command -v mpirun >/dev/null; then
  python3 bench/scale.py --build "$build" --rounds 3 --resolution 2048x1536
fi
python3 bench/scale_model.py --build "$build"
