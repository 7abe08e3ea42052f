#!/usr/bin/env python3
"""Writes scenes/sierpinski-room.json: Meyer 1990, plate 4 -- a highly reflective room with a
Sierpinski pyramid.

The pyramid is Haines' Standard Procedural Databases "tetra" (docs/reference.md): start
at centre (0, 0, 0) with half-size 1; a leaf is the tetrahedron on the cube corners with
x*y*z = +1; recurse into the four sub-cubes at those corners (centres offset by +-w/2,
half-size w/2). Level k has 4^k tetrahedra. The camera is the database's own. The room is
built around the pyramid in the frame whose up axis is the camera's up, (-1, -1, 1)/sqrt(3).

Usage: scenes/tools/sierpinski_room.py [--level K] [--output FILE]
"""
import argparse
import json
import math

CORNERS = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]


def tetrahedra(centre, half, level):
    if level == 0:
        return [[tuple(c + half * k for c, k in zip(centre, corner)) for corner in CORNERS]]
    out = []
    for corner in CORNERS:
        sub = tuple(c + 0.5 * half * k for c, k in zip(centre, corner))
        out += tetrahedra(sub, 0.5 * half, level - 1)
    return out


def normalize(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def rounded(v):
    return [round(x, 9) for x in v]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--level", type=int, default=4)
    parser.add_argument("--output", default="scenes/sierpinski-room.json")
    args = parser.parse_args()

    objects = []
    # Each tetrahedron as a polyhedron, faces wound outward.
    for k, t in enumerate(tetrahedra((0.0, 0.0, 0.0), 1.0, args.level)):
        centre = tuple(sum(p[i] for p in t) / 4 for i in range(3))
        faces = []
        for face in ([0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]):
            a, b, c = (t[i] for i in face)
            n = cross(sub(b, a), sub(c, a))
            if dot(n, sub(a, centre)) < 0:
                face = [face[0], face[2], face[1]]
            faces.append(face)
        objects.append({"type": "polyhedron", "name": "tetrahedron %d" % k, "material": "gold",
                        "vertices": [rounded(p) for p in t], "faces": faces})

    # The room's frame: up along the camera's up; the base of the pyramid is the face opposite
    # the corner (-1, -1, 1), at distance 1/sqrt(3) below the centre.
    up = normalize((-1, -1, 1))
    right = normalize(cross(up, (1, 0, 0)))
    front = cross(right, up)
    floor_level = -1.0 / math.sqrt(3.0)

    def at(x, y, z):  # room coordinates (x right, y up, z front) to world
        return rounded(tuple(x * r + (y + floor_level) * u + z * f for r, u, f in zip(right, up, front)))

    w, h = 4.0, 3.6  # half-width of the room, height

    def quad(name, material, a, b, c, d):
        objects.append({"type": "polygon", "name": name, "material": material,
                        "vertices": [at(*a), at(*b), at(*c), at(*d)]})

    # Faces wound to face into the room.
    quad("floor", "glossy floor", (-w, 0, -w), (-w, 0, w), (w, 0, w), (w, 0, -w))
    quad("ceiling", "ceiling", (-w, h, -w), (w, h, -w), (w, h, w), (-w, h, w))
    quad("mirror wall", "mirror", (-w, 0, w), (-w, h, w), (w, h, w), (w, 0, w))
    quad("mirror wall", "mirror", (w, 0, -w), (w, 0, w), (w, h, w), (w, h, -w))
    quad("wall", "wall", (-w, 0, -w), (-w, h, -w), (-w, h, w), (-w, 0, w))
    quad("wall", "wall", (-w, 0, -w), (w, 0, -w), (w, h, -w), (-w, h, -w))
    quad("ceiling light", "light", (-1.2, h - 0.001, -1.2), (1.2, h - 0.001, -1.2), (1.2, h - 0.001, 1.2),
         (-1.2, h - 0.001, 1.2))

    scene = {
        "description": ("Meyer 1990, plate 4: a highly reflective room (two mirror walls, a glossy floor) with a "
                        "level-%d Sierpinski pyramid of %d tetrahedra (Haines' SPD 'tetra', its camera). Generated "
                        "by scenes/tools/sierpinski_room.py --level %d." % (args.level, 4 ** args.level, args.level)),
        "camera": {"eye": [1.022846, -3.177154, -2.174512], "look_at": [-0.004103, -0.004103, 0.216539],
                   "up": [-0.816497, -0.816497, 0.816497], "fov": 45, "resolution": [512, 512]},
        "render": {"hemicube": 64, "xy_jitter": True, "orientation_jitter": True, "adaptive_depth": 2,
                   "reflection_depth": 2, "clip": 1, "seed": 4},
        "materials": {
            "gold": {"diffuse": [0.55, 0.38, 0.12], "specular": [0.35, 0.3, 0.2], "frustum": {"angle": 8, "resolution": 3}},
            "glossy floor": {"diffuse": [0.35, 0.35, 0.38], "specular": [0.45, 0.45, 0.45],
                             "frustum": {"angle": 6, "resolution": 3}},
            "mirror": {"specular": [0.85, 0.85, 0.85]},
            "wall": {"diffuse": [0.7, 0.68, 0.62]},
            "ceiling": {"diffuse": [0.75, 0.75, 0.75]},
            "light": {"emission": [7, 7, 6.5]},
        },
        "objects": objects,
    }
    with open(args.output, "w") as out:
        json.dump(scene, out, indent=1)
        out.write("\n")


if __name__ == "__main__":
    main()
