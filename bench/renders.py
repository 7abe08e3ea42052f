#!/usr/bin/env python3
"""Whole renders of the shipped scenes, by direct-light method: wall times of whole processes.

Each scene at its own resolution and anti-aliasing, on all threads, written to .pfm (which
needs no image library, so the time is the render's own plus process start). The commands
are interleaved round by round so that the machine's drift hits all of them alike; prints the
median and the minimum of each in seconds, as a Markdown table.

Usage: bench/renders.py [--build build/release] [--rounds 3]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

METHODS = [
    ("full hemi-cube", ["--set", "render.light_directed=false"]),
    ("light-directed", []),
    ("exact", ["--integrator", "exact"]),
]
SCENES = [
    ("room.json", []),
    ("cornell-box.json", []),
    ("sierpinski-room.json", ["--resolution", "128x128"]),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    out = os.path.join(tempfile.mkdtemp(prefix="hcrt_renders_"), "image.pfm")
    runs = [(scene, method, [hcrt, "render", os.path.join(ROOT, "scenes", scene), "-q", "-o", out]
             + extra + margs)
            for scene, extra in SCENES for method, margs in METHODS]
    times = {(s, m): [] for s, m, _ in runs}
    for _ in range(args.rounds):
        for scene, method, command in runs:
            start = time.perf_counter()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            times[(scene, method)].append(time.perf_counter() - start)
    print("| scene | " + " | ".join(m for m, _ in METHODS) + " |")
    print("|---|" + "---|" * len(METHODS))
    for scene, extra in SCENES:
        label = f"`{scene}`" + (f" at {extra[1]}" if extra else "")
        cells = [f"{statistics.median(times[(scene, m)]):.2f} s (min {min(times[(scene, m)]):.2f})"
                 for m, _ in METHODS]
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
