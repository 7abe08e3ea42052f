"""RMSE between two linear EXR images over the pixels where the reference (the second) is at
most 1, i.e. not a light, as a share of the reference's mean there; run by Blender's Python,
which reads EXR:

    blender -b --factory-startup -P bench/cycles/compare.py -- A.exr REFERENCE.exr [BLOCK]

With BLOCK, both images are first averaged over BLOCK x BLOCK pixel blocks (blocks holding a
light pixel left out): the renderers place and filter edges differently within a pixel, and
blocks compare the light itself rather than where each puts an edge.
"""
import math
import sys

import bpy


def load(path):
    image = bpy.data.images.load(path)
    values = list(image.pixels[:])
    return image.size, [values[i:i + 3] for i in range(0, len(values), 4)]


argv = sys.argv[sys.argv.index("--") + 1:]
(size_a, a), (size_r, ref) = load(argv[0]), load(argv[1])
block = int(argv[2]) if len(argv) > 2 else 1
if tuple(size_a) != tuple(size_r):
    raise SystemExit(f"compare.py: sizes differ: {tuple(size_a)} and {tuple(size_r)}")
w, h = size_r
pairs = []
for by in range(0, h - block + 1, block):
    for bx in range(0, w - block + 1, block):
        cells = [(by + j) * w + bx + i for j in range(block) for i in range(block)]
        if any(max(ref[c]) > 1.0 for c in cells):
            continue
        pairs.append(([sum(a[c][k] for c in cells) / len(cells) for k in range(3)],
                      [sum(ref[c][k] for c in cells) / len(cells) for k in range(3)]))
n = 3 * len(pairs)
sum_a = sum(sum(pa) for pa, _ in pairs)
sum_r = sum(sum(pr) for _, pr in pairs)
se = sum(sum((x - y) ** 2 for x, y in zip(pa, pr)) for pa, pr in pairs)
mean_r, mean_a, rmse = sum_r / n, sum_a / n, math.sqrt(se / n)
print(f"compare: {len(pairs)} {block}x{block} blocks (lights left out), reference mean "
      f"{mean_r:.5f}, A mean {mean_a:.5f} ({mean_a / mean_r - 1:+.2%}), RMSE {rmse:.5f} "
      f"({rmse / mean_r:.2%} of the mean)")
