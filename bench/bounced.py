#!/usr/bin/env python3
"""Bounced light against direct light: whole-process wall times and peak memory.

Each scene at its own resolution and settings, on 2 threads, written to .pfm: direct light
only (`render.indirect = none`), bounced light with the irradiance cache (the default with
radiosity) and bounced light with a full gather at every shaded point
(`render.irradiance_cache = false`). The commands are interleaved round by round so that the
machine's drift hits all of them alike; prints, as a Markdown table, the median time of each
and its ratio to direct light's, and the peak resident memory (the largest over the rounds)
with its ratio.

Usage: bench/bounced.py [--build build/release] [--rounds 2] [--scene FILE.json ...]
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
    ("direct", ["--set", "render.indirect=none"]),
    ("bounced, cache", ["--set", "render.indirect=radiosity"]),
    ("bounced, full gather", ["--set", "render.indirect=radiosity",
                              "--set", "render.irradiance_cache=false"]),
]
SCENES = ["cornell-box.json", "room.json", "default.json", "rock.json"]


def run(command):
    """Wall seconds and peak resident kilobytes of one process."""
    start = time.perf_counter()
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - start
    if status != 0:
        raise SystemExit(f"bounced.py: {' '.join(command)} failed")
    return seconds, usage.ru_maxrss


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--scene", action="append",
                        help="a scene file (default: the shipped scenes above)")
    args = parser.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    out = os.path.join(tempfile.mkdtemp(prefix="hcrt_bounced_"), "image.pfm")
    scenes = args.scene or [os.path.join(ROOT, "scenes", s) for s in SCENES]
    runs = [(scene, method, [hcrt, "render", scene, "-q", "--threads", "2", "-o", out] + extra)
            for scene in scenes for method, extra in METHODS]
    times = {(s, m): [] for s, m, _ in runs}
    memory = {(s, m): 0 for s, m, _ in runs}
    for _ in range(args.rounds):
        for scene, method, command in runs:
            seconds, kilobytes = run(command)
            times[(scene, method)].append(seconds)
            memory[(scene, method)] = max(memory[(scene, method)], kilobytes)
    print("| scene | " + " | ".join(m for m, _ in METHODS) + " |")
    print("|---|" + "---|" * len(METHODS))
    for scene in scenes:
        base_t = statistics.median(times[(scene, "direct")])
        base_m = memory[(scene, "direct")]
        cells = []
        for method, _ in METHODS:
            t = statistics.median(times[(scene, method)])
            m = memory[(scene, method)]
            ratio = "" if method == "direct" else f" ({t / base_t:.1f}x, {m / base_m:.2f}x)"
            cells.append(f"{t:.2f} s, {m / 1024:.0f} MB{ratio}")
        print(f"| `{os.path.basename(scene)}` | " + " | ".join(cells) + " |")
    # Issue 31's targets: the cache at most 2x direct light's time in the shipped rooms, and a
    # scanned mesh at most 3x its time and 2x its memory.
    print()
    print("| against the targets | time, cache / direct | memory, cache / direct |")
    print("|---|---|---|")
    for scene in scenes:
        name = os.path.basename(scene)
        mesh = name in ("rock.json", "bunny.json")
        t = (statistics.median(times[(scene, "bounced, cache")]) /
             statistics.median(times[(scene, "direct")]))
        m = memory[(scene, "bounced, cache")] / memory[(scene, "direct")]
        time_cell = f"{t:.1f}x against at most {3 if mesh else 2}x, " + \
            ("met" if t <= (3 if mesh else 2) else "missed")
        memory_cell = (f"{m:.2f}x against at most 2x, {'met' if m <= 2 else 'missed'}"
                       if mesh else "(no target)")
        print(f"| `{name}` | {time_cell} | {memory_cell} |")


if __name__ == "__main__":
    main()
