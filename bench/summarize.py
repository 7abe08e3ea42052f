#!/usr/bin/env python3
"""Markdown tables from Google Benchmark JSON (--benchmark_out), for docs/benchmarks.md.

Each benchmark's best repetition counts (the shortest time), as in bench/ratio_reporter.h;
every ratio is of two benchmarks of the same file (one process). bench/run_all.sh writes the
files and calls this, with --out, to write each table to a file of its own in that folder:
    bench/summarize.py [--out FOLDER] out/bench/raster.json out/bench/integrator.json \
        out/bench/light_directed.json out/bench/mesh_load.json
"""
import contextlib
import io
import json
import os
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
    # Issue 3's targets: the room at n = 32 against Embree, and 1-pixel triangles.
    targets = [(1000, 8.0), (10000, 4.0), (100000, 2.5)]
    cells = []
    for tris, target in targets:
        r = rows.get(("room", tris, 32), {})
        if "raster" in r and "embree" in r:
            ratio = us(r["embree"]) / us(r["raster"])
            cells.append(f"{ratio:.2f}x against at least {target:g}x, "
                         f"{'met' if ratio >= target else 'missed'}")
        else:
            cells.append("not measured")
    one = best.get("throughput/512x512/px:1")
    cells.append(f"{one['Mtris/s']:.1f} Mtris/s against at least 25, "
                 f"{'met' if one['Mtris/s'] >= 25 else 'missed'}" if one else "not measured")
    print()
    print("| against the targets | ~1k triangles | ~10k | ~100k | 1-pixel triangles |")
    print("|---|---|---|---|---|")
    print("| best of the repetitions | " + " | ".join(cells) + " |")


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


ACCURACY_SCENES = [
    ("thin-light", "thin 2 x 0.1 light, square occluder"),
    ("large-light-L-occluder", "large light, L-shaped occluder"),
    ("tilted-occluder", "tilted occluder"),
    ("three-occluders", "three occluders at three heights"),
    ("L-shaped-light", "L-shaped light"),
    ("small-high-light", "small light high above"),
]


def light_directed_tables(best):
    acc = {n: b for n, b in best.items() if n.startswith("accuracy/")}
    if acc:
        print("| scene | full n = 32 | full n = 128 | light-directed K = 8 | K = 16 | K = 32 | "
              "K = 16 time / full n = 32 | K = 16 pixels per point |")
        print("|---|---|---|---|---|---|---|---|")
        for key, label in ACCURACY_SCENES:
            r = {n.split("/")[-1]: b for n, b in acc.items() if n.split("/")[1] == key}
            if not all(k in r for k in ("full32", "full128", "directed8", "directed16",
                                        "directed32")):
                continue
            ratio = us(r["directed16"]) / us(r["full32"])
            print(f"| {label} | {r['full32']['rmse%']:.2f}% | {r['full128']['rmse%']:.2f}% | "
                  f"{r['directed8']['rmse%']:.2f}% | **{r['directed16']['rmse%']:.2f}%** | "
                  f"{r['directed32']['rmse%']:.3f}% | {ratio:.2f} | "
                  f"{r['directed16']['px/pt']:.0f} |")
        print()
    cost = {n: b for n, b in best.items() if n.startswith("cost/")}
    if not cost:
        return
    scenes = sorted({n.split("/")[1] for n in cost}, key=["room", "cornell-box",
                                                           "sierpinski-room"].index)
    print("| scene | full n = 32 | light-directed K = 4 | K = 8 | K = 16 | exact | auto |")
    print("|---|---|---|---|---|---|---|")
    for scene in scenes:
        r = {n.split("/")[-1]: b for n, b in cost.items() if n.split("/")[1] == scene}

        def cell(k, bold=False):
            b = r[k]
            text = f"{b['us/pt'] * 1e6:.1f} us"  # (the counter is in seconds)
            if k != "exact":
                text += f", {b['rmse%']:.2f}%"
            return f"**{text}**" if bold else text
        print(f"| `{scene}.json` | {cell('full32')} | {cell('directed4')} | "
              f"{cell('directed8')} | {cell('directed', True)} | {cell('exact')} | "
              f"{cell('auto')} |")
    print()
    print("| scene | pixels per point, full / light-directed | windows per point | "
          "triangles submitted per point, full / light-directed | light-directed / full | "
          "light-directed / exact | auto / exact |")
    print("|---|---|---|---|---|---|---|")
    for scene in scenes:
        r = {n.split("/")[-1]: b for n, b in cost.items() if n.split("/")[1] == scene}
        f, d, e, a = r["full32"], r["directed"], r["exact"], r["auto"]
        print(f"| `{scene}.json` | {f['px/pt']:.0f} / {d['px/pt']:.0f} | {d['win/pt']:.2f} | "
              f"{f['tris/pt']:.0f} / {d['tris/pt']:.0f} | {d['us/pt'] / f['us/pt']:.2f} | "
              f"{d['us/pt'] / e['us/pt']:.2f} | {a['us/pt'] / e['us/pt']:.2f} |")
    print()


MESH_FORMATS = [("obj", "OBJ"), ("ply_ascii", "PLY, ASCII"), ("ply_binary", "PLY, binary"),
                ("stl_binary", "STL, binary"), ("glb", "glTF, .glb")]


def mesh_load_table(best):
    rows = [(label, best.get(f"mesh_load/hcrt/{k}"), best.get(f"mesh_load/assimp/{k}"))
            for k, label in MESH_FORMATS]
    rows = [r for r in rows if r[1]]
    if not rows:
        return
    print("| format | file size | hcrt | assimp | assimp / hcrt |")
    print("|---|---|---|---|---|")
    for label, h, a in rows:
        ms_h = us(h) / 1e3
        if a:
            ms_a = us(a) / 1e3
            print(f"| {label} | {h['MB']:.1f} MB | {ms_h:.2f} ms | {ms_a:.2f} ms | "
                  f"{ms_a / ms_h:.2f}x |")
        else:
            print(f"| {label} | {h['MB']:.1f} MB | {ms_h:.2f} ms | (not built) | |")
    print()


def main():
    args = sys.argv[1:]
    out = None
    if args[:1] == ["--out"]:
        out, args = args[1], args[2:]
    for path in args:
        context, best = best_runs(path)
        tables = [("raster", lambda: raster_tables(best)), ("paired", lambda: paired_table(path)),
                  ("integrator", lambda: integrator_table(best)),
                  ("light_directed", lambda: light_directed_tables(best)),
                  ("mesh_load", lambda: mesh_load_table(best))]
        for name, table in tables:
            if out is None:
                table()
                continue
            # Each table to a file of its own (bench/report.py puts it in its place), if it
            # prints anything from this file's benchmarks.
            text = io.StringIO()
            with contextlib.redirect_stdout(text):
                table()
            if text.getvalue().strip():
                with open(os.path.join(out, name + ".md"), "w") as f:
                    f.write(text.getvalue())
        if out is None:
            print()


if __name__ == "__main__":
    main()
