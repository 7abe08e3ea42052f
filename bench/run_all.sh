#!/usr/bin/env bash
# Every benchmark of docs/benchmarks.md in one run, and the page itself:
#   bench/run_all.sh > docs/benchmarks.md
# Run it on an idle machine, from a Release build in build/release (or BUILD=...), with
# libassimp-dev installed for the mesh readers' peer (optional) and mpirun for the rank tables
# (optional). The Google Benchmark JSON goes to out/bench/, each table to out/bench/tables/,
# progress to standard error; the page is bench/report/*.md with the tables in their places
# (bench/report.py).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD:-build/release}
out=out/bench
tables=$out/tables
rm -rf "$tables"
mkdir -p "$tables"
interleaved=(--benchmark_enable_random_interleaving=true --benchmark_out_format=json)
"$build/bench/bench_raster" --benchmark_repetitions=5 "${interleaved[@]}" \
    --benchmark_out="$out/raster.json" >&2
"$build/bench/bench_integrator" --benchmark_repetitions=3 "${interleaved[@]}" \
    --benchmark_out="$out/integrator.json" >&2
"$build/bench/bench_light_directed" --benchmark_repetitions=3 --benchmark_min_time=0.2 \
    "${interleaved[@]}" --benchmark_out="$out/light_directed.json" >&2
"$build/bench/bench_mesh_load" --benchmark_repetitions=5 "${interleaved[@]}" \
    --benchmark_out="$out/mesh_load.json" >&2
bench/summarize.py --out "$tables" "$out/raster.json" "$out/integrator.json" \
    "$out/light_directed.json" "$out/mesh_load.json"
python3 bench/startup.py --build "$build" --rounds 15 > "$tables/startup.md"
python3 bench/renders.py --build "$build" --rounds 2 > "$tables/renders.md"
# Bounced light against direct light; the bunny where its mesh has been fetched
# (bench/scenes/bunny.json says from where).
scenes=(--scene scenes/cornell-box.json --scene scenes/room.json --scene scenes/default.json
        --scene scenes/rock.json)
[ -f bench/scenes/stanford-bunny.obj ] && scenes+=(--scene bench/scenes/bunny.json)
python3 bench/bounced.py --build "$build" --rounds 2 "${scenes[@]}" > "$tables/bounced.md"
python3 bench/checkpoint.py --build "$build" --rounds 3 > "$tables/checkpoint.md"
# Scale: memory at any resolution, crops and 2 ranks against 2 threads (needs mpirun), then
# the model of many ranks.
if command -v mpirun >/dev/null; then
  python3 bench/scale.py --build "$build" --rounds 3 --resolution 2048x1536 > "$tables/scale.md"
fi
python3 bench/scale_model.py --build "$build" > "$tables/scale_model.md"
bench/report.py bench/report "$tables"
