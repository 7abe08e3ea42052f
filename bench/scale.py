#!/usr/bin/env python3
"""Issue 19's measurements: memory at any resolution, crops, and renders over MPI ranks.

Prints markdown tables:
- peak resident memory and wall time of renders at growing resolutions with every AOV, on a
  scene whose camera sees nothing but sky (so that the pixels cost little and the image's
  memory shows), against the same build's estimate (hcrt info's figure);
- a 64 x 64 crop of a 16384 x 16384 frame;
- K ranks x T threads against 1 rank x K*T threads, run alternately ROUNDS times, the best
  and the median of each, with the images compared byte for byte. The throughput ratio is the 1-rank wall
  time over the K-rank one (1.0: no cost for the processes).

Usage: bench/scale.py [--build build/release] [--rounds 3] [--ranks 2] [--threads 1]
                      [--sizes 1024,4096,16384] [--scene scenes/room.json --resolution 1024x768]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def timed(cmd):
    """Wall seconds and peak resident MB of a command (GNU time)."""
    t = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit("failed: %s\n%s" % (" ".join(cmd), r.stderr))
    kb = int(r.stderr.strip().splitlines()[-1])
    return wall, kb / 1024.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--threads", type=int, default=1, help="threads per rank")
    parser.add_argument("--sizes", default="1024,4096,16384")
    parser.add_argument("--scene", default=os.path.join(ROOT, "scenes", "room.json"))
    parser.add_argument("--resolution", default="1024x768")
    parser.add_argument("--skip-memory", action="store_true")
    args = parser.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    out = tempfile.mkdtemp(prefix="hcrt_scale_")

    if not args.skip_memory:
        # plate2-large with the camera turned to the sky: every box is rasterized and written,
        # almost no pixel is shaded.
        sky = [os.path.join(ROOT, "scenes", "plate2-large.json"), "--set",
               "camera.look_at=[0,13.4,-5.0]"]
        print("| frame | wall s | peak RSS MB | hcrt info's bound MB | whole image MB |")
        print("|---|---|---|---|---|")
        runs = [(int(n), ".exr", True) for n in args.sizes.split(",")]
        runs.append((runs[-1][0], ".png", False))
        for n, ext, aov in runs:
            res = "%dx%d" % (n, n)
            path = os.path.join(out, "sky" + ext)
            flags = ["--aov"] if aov else []
            wall, mb = timed([hcrt, "render"] + sky + ["-o", path, "-q", "--resolution", res] +
                             flags)
            os.remove(path)
            info = subprocess.run([hcrt, "info"] + sky + ["--resolution", res] + flags,
                                  capture_output=True, text=True).stdout
            bound = re.search(r"memory\s+at most about (\d+) MiB", info)
            channels = 15 if aov else 3
            print("| %s %s%s | %.1f | %.0f | %s | %.0f |" %
                  (res, ext, ", every AOV" if aov else "", wall, mb,
                   "%.0f" % (int(bound.group(1)) * 1.048576) if bound else "?",
                   n * n * channels * 4 / 1e6))
        crop = os.path.join(out, "crop.exr")
        wall, mb = timed([hcrt, "render", os.path.join(ROOT, "scenes", "room.json"), "-o", crop,
                          "-q", "--aov", "--resolution", "16384x16384", "--crop",
                          "8000,8000,8064,8064"])
        print("\nA 64 x 64 crop of the room at 16384 x 16384 with every AOV: %.2f s wall, "
              "%.0f MB peak RSS.\n" % (wall, mb))

    k, t = args.ranks, args.threads
    mpirun = ["mpirun", "--oversubscribe", "-np", str(k)]
    if os.geteuid() == 0:
        mpirun.append("--allow-run-as-root")
    base = [hcrt, "render", args.scene, "-q", "--resolution", args.resolution]
    one_png, many_png = os.path.join(out, "one.png"), os.path.join(out, "many.png")
    one, many = [], []
    for _ in range(args.rounds):
        one.append(timed(base + ["-o", one_png, "--threads", str(k * t)])[0])
        many.append(timed(mpirun + base + ["-o", many_png, "--threads", str(t)])[0])
    same = open(one_png, "rb").read() == open(many_png, "rb").read()
    print("| %s at %s | best wall s of %d | median |" % (os.path.basename(args.scene),
                                                        args.resolution, args.rounds))
    print("|---|---|---|")
    print("| 1 rank x %d threads | %.2f | %.2f |" % (k * t, min(one), statistics.median(one)))
    print("| %d ranks x %d thread%s | %.2f | %.2f |" % (k, t, "" if t == 1 else "s", min(many),
                                                       statistics.median(many)))
    print("\nThroughput of %d ranks against 1: %.2fx best, %.2fx median; images %s." %
          (k, min(one) / min(many), statistics.median(one) / statistics.median(many),
           "byte-identical" if same else "DIFFERENT"))

if __name__ == "__main__":
    main()
