#!/usr/bin/env python3
"""Writes scenes/meshes/rock.ply: a scan-sized mesh for the gallery, made here rather than
downloaded (nothing may be fetched at run time, and a public scan's licence would travel with
it). It is a sphere of 360 segments around and 180 rings, 128,880 triangles, pushed in and out by a fixed sum
of sinusoids in 3-D, so that it is lumpy like a scanned stone, and flattened at its base so it
sits on the floor. Binary little-endian PLY, as scanners write it.

Usage: scenes/tools/make_rock.py [--segments N] [--output FILE]
"""
import argparse
import math
import os
import random
import struct


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--segments", type=int, default=360)
    parser.add_argument("--output", default=os.path.join(here, "..", "meshes", "rock.ply"))
    args = parser.parse_args()
    n = args.segments
    rings = n // 2 + 1

    rng = random.Random(1990)
    waves = []
    for k in range(24):
        d = [rng.gauss(0, 1) for _ in range(3)]
        length = math.sqrt(sum(c * c for c in d))
        freq = 1.5 + 9.0 * rng.random()
        waves.append(([c / length * freq for c in d], rng.uniform(0, 2 * math.pi), 0.1 / math.sqrt(freq)))

    def point(theta, phi):
        x = math.sin(theta) * math.cos(phi)
        y = math.cos(theta)
        z = math.sin(theta) * math.sin(phi)
        r = 1.0 + sum(a * math.sin(d[0] * x + d[1] * y + d[2] * z + p) for d, p, a in waves)
        x, y, z = 1.2 * r * x, 0.8 * r * y, 0.9 * r * z
        return x, max(y, -0.55), z

    verts = [point(0.0, 0.0)]
    for i in range(1, rings - 1):
        for j in range(n):
            verts.append(point(math.pi * i / (rings - 1), 2 * math.pi * j / n))
    verts.append(point(math.pi, 0.0))
    bottom = len(verts) - 1

    def ring(i, j):
        return 1 + (i - 1) * n + (j % n)

    faces = []
    for j in range(n):  # outward: counter-clockwise seen from outside
        faces.append((0, ring(1, j + 1), ring(1, j)))
        faces.append((bottom, ring(rings - 2, j), ring(rings - 2, j + 1)))
    for i in range(1, rings - 2):
        for j in range(n):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
            faces.append((a, b, c))
            faces.append((a, c, d))

    lift = -min(v[1] for v in verts)
    header = ("ply\nformat binary_little_endian 1.0\ncomment hcrt scenes/tools/make_rock.py\n"
              "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
              "element face %d\nproperty list uchar int vertex_indices\nend_header\n"
              % (len(verts), len(faces)))
    with open(args.output, "wb") as f:
        f.write(header.encode())
        f.write(b"".join(struct.pack("<3f", x, y + lift, z) for x, y, z in verts))
        f.write(b"".join(struct.pack("<B3i", 3, *t) for t in faces))
    print("%s: %d vertices, %d triangles" % (args.output, len(verts), len(faces)))


if __name__ == "__main__":
    main()
