#!/usr/bin/env python3
"""A model of renders over many MPI ranks, from costs measured on this machine.

Measures, for each gallery scene at its own resolution: the thread-seconds one item-buffer box
takes (render wall time x threads / boxes, 2 threads), and what a process pays before its
first box (the whole command's wall time less the render's, to .pfm so that no image library
loads), including the radiosity pre-pass, which every rank repeats. Takes from
bench_stream (run here) what rank 0 pays per box it receives: putting the box in place and
writing its EXR tile (RGB, and with every AOV), plus its bytes over the network at an assumed
BANDWIDTH.

Then, for R ranks of T threads (P = R*T workers) and N boxes of t thread-seconds each:
    time(R)       = S + max(t * ceil(N / P), N * c0)
    efficiency(R) = (N * t / P) / time(R)
S: the start-up (measured, plus MPI_INIT seconds for mpirun and MPI_Init); c0: rank 0's cost
per box. Printed for R = 1, 16, 256, 4096 at T = 16, for each scene at its gallery size, at
3840 x 2160 and at 16384 x 16384 (the same cost per box: the same view at more pixels), with
what limits the efficiency at 256 ranks: too few boxes for the workers, rank 0's writing, or
the start-up.

Usage: bench/scale_model.py [--build build/release] [--bandwidth 1.25e9] [--mpi-init 1.0]
"""
import argparse
import json
import math
import os
import re
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENES = [("default", "default", []), ("cornell-box", "cornell-box", []),
          ("room", "room", []), ("rock", "rock", []),
          ("sierpinski-room", "sierpinski-room", []),
          ("room-radiosity", "room", ["--set", "render.indirect=radiosity"])]
BOX = 64


def seconds(text):
    """format_duration's text back to seconds."""
    m = re.fullmatch(r"(\d+)h(\d+)m", text)
    if m:
        return int(m.group(1)) * 3600 + int(m.group(2)) * 60
    m = re.fullmatch(r"(\d+)m(\d+)s", text)
    if m:
        return int(m.group(1)) * 60 + int(m.group(2))
    return float(text.rstrip("s"))


def measure_scene(hcrt, scene, extra, out):
    info = subprocess.run([hcrt, "info", os.path.join(ROOT, "scenes", scene + ".json")],
                          capture_output=True, text=True, check=True).stdout
    w, h = map(int, re.search(r"image\s+(\d+)x(\d+)", info).groups())
    t0 = time.perf_counter()
    r = subprocess.run([hcrt, "render", os.path.join(ROOT, "scenes", scene + ".json"), "-o",
                        os.path.join(out, "m.pfm"), "--threads", "2"] + extra,
                       capture_output=True, text=True, check=True)
    whole = time.perf_counter() - t0
    render = seconds(re.search(r"wall time\s+(\S+)", r.stderr).group(1))
    # The radiosity pre-pass runs before the first box, on every rank: start-up, not boxes.
    prepass = re.search(r"radiosity .* (\S+); \d+ gathers", r.stderr)
    prepass = seconds(prepass.group(1)) if prepass else 0.0
    boxes = math.ceil(w / BOX) * math.ceil(h / BOX)
    return {"w": w, "h": h, "boxes": boxes, "t": (render - prepass) * 2 / boxes,
            "start": max(0.0, whole - render) + prepass}


def rank0_costs(build):
    out = os.path.join(tempfile.mkdtemp(prefix="hcrt_model_"), "stream.json")
    subprocess.run([os.path.join(build, "bench", "bench_stream"), "--benchmark_repetitions=3",
                    "--benchmark_out=" + out, "--benchmark_out_format=json",
                    "--benchmark_filter=write/exr|queue"], capture_output=True, check=True)
    best = {}
    for b in json.load(open(out))["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        scale = {"us": 1e-6, "ms": 1e-3, "ns": 1e-9, "s": 1.0}[b["time_unit"]]
        name = b["run_name"]
        best[name] = min(best.get(name, 1e9), b["real_time"] * scale)
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--bandwidth", type=float, default=1.25e9,
                        help="bytes per second into rank 0 (10 GbE: 1.25e9)")
    parser.add_argument("--mpi-init", type=float, default=1.0,
                        help="seconds for mpirun to start the ranks and MPI_Init")
    parser.add_argument("--threads", type=int, default=16, help="threads per rank")
    args = parser.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    out = tempfile.mkdtemp(prefix="hcrt_model_")
    costs = rank0_costs(args.build)
    place = costs["queue/elsewhere"]
    rgb_bytes, aov_bytes = BOX * BOX * 3 * 4, BOX * BOX * 15 * 4
    c0 = {"RGB": place + costs["write/exr-rgb-tile"] + rgb_bytes / args.bandwidth,
          "AOV": place + costs["write/exr-aov-tile"] + aov_bytes / args.bandwidth}
    print("Rank 0 per box received: %.0f us for an RGB EXR tile (%.0f us writing, %.0f us of "
          "network at %.2g B/s), %.0f us with every AOV (%.0f us writing, %.0f us of network); "
          "putting a box in place %.1f us.\n" %
          (c0["RGB"] * 1e6, costs["write/exr-rgb-tile"] * 1e6, rgb_bytes / args.bandwidth * 1e6,
           args.bandwidth, c0["AOV"] * 1e6, costs["write/exr-aov-tile"] * 1e6,
           aov_bytes / args.bandwidth * 1e6, place * 1e6))
    ranks = [1, 16, 256, 4096]
    T = args.threads
    print("| scene | frame | boxes | thread-s per box | start-up s | " +
          " | ".join("%d x %d" % (r, T) for r in ranks) + " | limit at 256 x %d |" % T)
    print("|---|---|---|---|---|" + "---|" * len(ranks) + "---|")
    for name, scene, extra in SCENES:
        m = measure_scene(hcrt, scene, extra, out)
        for fw, fh in [(m["w"], m["h"]), (3840, 2160), (16384, 16384)]:
            n = math.ceil(fw / BOX) * math.ceil(fh / BOX)
            t, c = m["t"], c0["RGB"]
            effs, limit = [], ""
            for r in ranks:
                p = r * T
                start = m["start"] + (args.mpi_init if r > 1 else 0.0)
                ideal = n * t / p
                total = start + max(t * math.ceil(n / p), n * c)
                effs.append(ideal / total)
                if r == 256:
                    # Each term's bound on the efficiency alone; the least is the limit.
                    bounds = {"boxes": n / (p * math.ceil(n / p)),
                              "rank 0 writing": min(1.0, t / (p * c)),
                              "start-up": ideal / (ideal + start)}
                    limit = min(bounds, key=bounds.get)
            print("| %s | %dx%d | %d | %.3f | %.2f | %s | %s |" %
                  (name, fw, fh, n, t, m["start"],
                   " | ".join("%.0f%%" % (100 * e) if e >= 0.01 else "<1%" for e in effs),
                   limit))


if __name__ == "__main__":
    main()
