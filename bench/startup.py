#!/usr/bin/env python3
"""What a run of hcrt pays before its first pixel: wall times of whole processes.

Runs each command ROUNDS times, the commands interleaved round by round so that the
machine's drift hits all of them alike, and prints the median and the minimum of each in
milliseconds, then the verdicts against issue 14's targets:
- hcrt --version, hcrt info and a bad-input exit under 50 ms;
- a render's wall time at most 50 ms over the larger of its image library's load alone and
  its own work (the same render to .pfm, which needs no image library). A .png render's
  library is libpng, linked into hcrt, so the .pfm run pays for it too; an .exr render's is
  the OpenEXR module (bench/load_image_io exr), a .tif or .jpg render's the libtiff and
  libjpeg-turbo module (bench/load_image_io tiff). No render loads OpenImageIO (`hcrt
  compare` reads other formats through it): its load alone is shown for comparison.

Usage: bench/startup.py [--build build/release] [--rounds 15]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--rounds", type=int, default=15)
    args = parser.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    load = os.path.join(args.build, "bench", "load_image_io")
    out = tempfile.mkdtemp(prefix="hcrt_startup_")
    scene = os.path.join(ROOT, "scenes", "plate2-thin.json")
    small = [hcrt, "render", scene, "-q", "--resolution", "32x32", "--hemicube", "8"]
    room = [hcrt, "render", os.path.join(ROOT, "scenes", "room.json"), "-q",
            "--resolution", "128x96"]
    commands = [
        ("hcrt --version", [hcrt, "--version"]),
        ("hcrt info scenes/room.json", [hcrt, "info", os.path.join(ROOT, "scenes", "room.json")]),
        ("bad input (missing scene)", [hcrt, "render", "/nonexistent.json", "-o",
                                       os.path.join(out, "x.png")]),
        ("OpenImageIO module load alone", [load]),
        ("OpenEXR module load alone", [load, "exr"]),
        ("TIFF/JPEG module load alone", [load, "tiff"]),
        ("render 32x32 to .pfm (own work)", small + ["-o", os.path.join(out, "s.pfm")]),
        ("render 32x32 to .png", small + ["-o", os.path.join(out, "s.png")]),
        ("render 32x32 to .exr", small + ["-o", os.path.join(out, "s.exr")]),
        ("render room 128x96 to .pfm (own work)", room + ["-o", os.path.join(out, "r.pfm")]),
        ("render room 128x96 to .png", room + ["-o", os.path.join(out, "r.png")]),
        ("render room 128x96 to .exr", room + ["-o", os.path.join(out, "r.exr")]),
        ("render room 128x96 to .hdr", room + ["-o", os.path.join(out, "r.hdr")]),
        ("render room 128x96 to .tif", room + ["-o", os.path.join(out, "r.tif")]),
        ("render room 128x96 to .jpg", room + ["-o", os.path.join(out, "r.jpg")]),
    ]
    times = {name: [] for name, _ in commands}
    for _ in range(args.rounds):
        for name, cmd in commands:
            t = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[name].append((time.perf_counter() - t) * 1e3)
    med = {name: statistics.median(v) for name, v in times.items()}
    print("| command | median ms | min ms |")
    print("|---|---|---|")
    for name, _ in commands:
        print("| %s | %.1f | %.1f |" % (name, med[name], min(times[name])))
    print()
    for name in ("hcrt --version", "hcrt info scenes/room.json", "bad input (missing scene)"):
        print("%-40s %6.1f ms  %s" % (name, med[name], "meets < 50 ms" if med[name] < 50 else "MISSES < 50 ms"))
    # PNG goes through libpng, linked into hcrt: the .pfm run pays its load too, so a PNG
    # render's library load is 0 here, as an HDR's (written by hcrt itself). EXR goes through
    # the OpenEXR module, TIFF and JPEG through the libtiff and libjpeg-turbo module.
    lib = {".png": 0.0, ".hdr": 0.0, ".exr": med["OpenEXR module load alone"],
           ".tif": med["TIFF/JPEG module load alone"], ".jpg": med["TIFF/JPEG module load alone"]}
    for render, own in (("render 32x32 to .png", "render 32x32 to .pfm (own work)"),
                        ("render 32x32 to .exr", "render 32x32 to .pfm (own work)"),
                        ("render room 128x96 to .png", "render room 128x96 to .pfm (own work)"),
                        ("render room 128x96 to .exr", "render room 128x96 to .pfm (own work)"),
                        ("render room 128x96 to .hdr", "render room 128x96 to .pfm (own work)"),
                        ("render room 128x96 to .tif", "render room 128x96 to .pfm (own work)"),
                        ("render room 128x96 to .jpg", "render room 128x96 to .pfm (own work)")):
        load = lib[render[-4:]]
        excess = med[render] - max(load, med[own])
        print("%-40s %+6.1f ms over max(load %.0f, work %.0f)  %s" % (
            render, excess, load, med[own], "meets <= 50 ms" if excess <= 50 else "MISSES <= 50 ms"))


if __name__ == "__main__":
    main()
