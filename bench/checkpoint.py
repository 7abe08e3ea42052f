#!/usr/bin/env python3
"""A render interrupted at 60% of its boxes and resumed from its checkpoint.

Per scene, on 2 threads, written to .exr: the whole render, timed; the same render with
`--checkpoint`, sent SIGINT once its checkpoint holds 60% of the boxes (the script reads the
file's records as they are appended); then the same command again, which resumes, timed.
Checks that the resumed image is the same bytes as the whole one, and prints, as a Markdown
table, the medians over the rounds of the whole render's time, its pre-pass (radiosity and
irradiance records, as the render reports them), the resumed run's time and the target,
0.5 x the whole render's time plus its pre-pass.

Usage: bench/checkpoint.py [--build build/release] [--rounds 3] [--scene FILE.json ...]
"""
import argparse
import os
import re
import signal
import statistics
import struct
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# Each with the size and settings that make it a render of seconds, not a fraction of one.
SCENES = [("default.json", "1024x768", []),
          ("cornell-box.json", "1024x1024", ["--set", "render.indirect=radiosity"]),
          ("room.json", "1024x768", ["--set", "render.indirect=radiosity"])]
HEADER = 24  # "HCRTCKP1", fingerprint, boxes, channels


def box_records(path):
    """The box records a checkpoint holds so far, and its box count (0, 0 before it has a header)."""
    try:
        with open(path, "rb") as f:
            head = f.read(HEADER)
            if len(head) < HEADER:
                return 0, 0
            boxes = struct.unpack_from("<I", head, 16)[0]
            count = 0
            while True:
                rec = f.read(16)
                if len(rec) < 16:
                    return count, boxes
                kind, _, values = struct.unpack("<IIQ", rec)
                f.seek(values * (4 if kind == 1 else 8) + 8, os.SEEK_CUR)
                count += kind == 1
    except FileNotFoundError:
        return 0, 0


def timed(command):
    start = time.perf_counter()
    proc = subprocess.run(command, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"checkpoint.py: {' '.join(command)} failed:\n{proc.stderr}")
    return time.perf_counter() - start, proc.stderr


def prepass_seconds(stats):
    """The pre-pass's seconds from a render's statistics."""
    total = 0.0
    for name in ("radiosity", "irradiance"):
        m = re.search(rf"^\s*{name}\s.*?, (\d+(?:\.\d+)?)(ms|s);", stats, re.M)
        if m:
            total += float(m.group(1)) / (1000.0 if m.group(2) == "ms" else 1.0)
    return total


def interrupt_at(command, path, share):
    proc = subprocess.Popen(command, stderr=subprocess.DEVNULL)
    while proc.poll() is None:
        done, boxes = box_records(path)
        if boxes and done >= share * boxes:
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.002)
    if proc.wait() != 1:
        raise SystemExit("checkpoint.py: the render ended before its interrupt")
    return box_records(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build", "release"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scene", action="append", help="scene file; default: the two below")
    args = ap.parse_args()
    hcrt = os.path.join(args.build, "apps", "hcrt")
    scenes = [(s, None, []) for s in args.scene] if args.scene else [
        (os.path.join(ROOT, "scenes", s), r, extra) for s, r, extra in SCENES]
    print("| scene | resolution, settings | whole render | its pre-pass | resumed at | resumed | "
          "target | same bytes |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for scene, resolution, extra in scenes:
            size = ["--resolution", resolution] if resolution else []
            base = [hcrt, "render", scene, "--threads", "2"] + size + extra
            whole_out, out = os.path.join(tmp, "whole.exr"), os.path.join(tmp, "ck.exr")
            ckpt = out + ".checkpoint"
            wholes, prepasses, resumes, shares, same = [], [], [], [], True
            for _ in range(args.rounds):
                seconds, stats = timed(base + ["-o", whole_out])
                wholes.append(seconds)
                prepasses.append(prepass_seconds(stats))
                done, boxes = interrupt_at(base + ["-o", out, "--checkpoint", "-q"], ckpt, 0.6)
                shares.append(done / boxes)
                seconds, _ = timed(base + ["-o", out, "--checkpoint", "-q"])
                resumes.append(seconds)
                with open(whole_out, "rb") as a, open(out, "rb") as b:
                    same = same and a.read() == b.read()
                same = same and not os.path.exists(ckpt)
            whole, prepass = statistics.median(wholes), statistics.median(prepasses)
            target = 0.5 * whole + prepass
            settings = " ".join(a for a in extra if a != "--set")
            print(f"| {os.path.basename(scene)} | {' '.join(filter(None, [resolution or 'its own', settings]))} | {whole:.2f} s | "
                  f"{prepass:.2f} s | {100 * statistics.median(shares):.0f}% | "
                  f"{statistics.median(resumes):.2f} s | {target:.2f} s | "
                  f"{'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
