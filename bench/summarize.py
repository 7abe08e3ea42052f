#!/usr/bin/env python3
"""Markdown tables from Google Benchmark JSON (--benchmark_out), for docs/benchmarks.md.

Each benchmark's best repetition counts (the shortest time), as in bench/ratio_reporter.h.
    bench/summarize.py out/bench/raster.json [out/bench/integrator.json]
"""
import json
import re
import sys


def best_runs(path):
    data = json.load(open(path))
    best = {}
    for b in data["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name = b["run_name"]
        if name not in best or b["real_time"] < best[name]["real_time"]:
            best[name] = b
    return data["context"], best


def us(b):
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b["time_unit"]]
    return b["real_time"] * scale


def raster_tables(best):
    rows = {}
    for name, b in best.items():
        m = re.match(r"hemicube/(\w+)/(raster|embree)/tris:(\d+)/n:(\d+)", name)
        if m:
            kind, vsp, tris, n = m.groups()
            rows.setdefault((kind, int(tris), int(n)), {})[vsp] = b
    if not rows:
        return
    print("| scene | triangles | n | tile rasterizer (us) | Embree (us) | speed-up | "
          "submitted/hc | set up/hc | tiles/hc |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (kind, tris, n), r in sorted(rows.items()):
        if "raster" not in r or "embree" not in r:
            continue
        a, e = r["raster"], r["embree"]
        print(f"| {kind} | {int(a['tris'])} | {n} | {us(a):.1f} | {us(e):.1f} | "
              f"{us(e) / us(a):.2f}x | {a['submitted/hc']:.0f} | {a['setup/hc']:.0f} | "
              f"{a['tiles/hc']:.0f} |")
    tp = [(n, b) for n, b in best.items() if n.startswith("throughput/")]
    if tp:
        if rows:
            print()
        print("| triangles of about | pixels per triangle | Mtris/s | Gpix/s |")
        print("|---|---|---|---|")
        for name, b in sorted(tp, key=lambda x: int(x[0].split(":")[-1])):
            print(f"| {name.split(':')[-1]} px | {b['px/tri']:.2f} | {b['Mtris/s']:.1f} | "
                  f"{b['Gpix/s']:.3f} |")


def paired_table(path):
    # hemicube_paired/*: the ratio measured inside each repetition; its median and range.
    data = json.load(open(path))
    ratios = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "iteration" and b["run_name"].startswith("hemicube_paired/"):
            ratios.setdefault(b["run_name"], []).append(b)
    if not ratios:
        return
    print()
    print("| paired (scene, triangles, n = 32) | tile rasterizer (us) | Embree (us) | "
          "speed-up, median | range |")
    print("|---|---|---|---|---|")
    for name, runs in sorted(ratios.items(), key=lambda x: (x[0].split("/")[1],
                                                           int(x[0].split(":")[1].split("/")[0]))):
        runs = sorted(runs, key=lambda b: b["speed-up"])
        mid = runs[len(runs) // 2]
        kind = name.split("/")[1]
        print(f"| {kind}, {int(mid['tris'])} | {mid['raster_us']:.1f} | {mid['embree_us']:.1f} | "
              f"{mid['speed-up']:.2f}x | {runs[0]['speed-up']:.2f}x to {runs[-1]['speed-up']:.2f}x |")
    print()


def integrator_table(best):
    hc = best.get("cornell/hemicubes-only")
    r1 = best.get("cornell/render/threads/1/iterations:1/real_time")
    r2 = best.get("cornell/render/threads/2/iterations:1/real_time")
    if not (hc and r1 and r2):
        return
    print("| measurement | value |")
    print("|---|---|")
    print(f"| rasterizer alone, Cornell hemi-cubes (n = 32) | {hc['hc/s']:.0f} hemi-cubes/s |")
    print(f"| render, 1 thread | {r1['wall_s']:.2f} s, {r1['hc/s']:.0f} hemi-cubes/s |")
    print(f"| render, 2 threads | {r2['wall_s']:.2f} s, {r2['hc/s']:.0f} hemi-cubes/s |")
    print(f"| hemi-cubes per image | {r1['hemicubes']:.0f} ({r1['spp']:.2f} samples per pixel) |")
    print(f"| integrator rate over rasterizer rate (1 thread) | {r1['hc/s'] / hc['hc/s']:.2f}x |")
    print(f"| speed-up 1 to 2 threads | {r1['wall_s'] / r2['wall_s']:.2f}x |")


for path in sys.argv[1:]:
    context, best = best_runs(path)
    reps = max(b.get("repetitions", 1) for b in best.values())
    print(f"<!-- {path}: {context['date']}, {context['num_cpus']} CPUs, best of {reps} -->")
    raster_tables(best)
    paired_table(path)
    integrator_table(best)
    print()
