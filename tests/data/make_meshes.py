#!/usr/bin/env python3
"""Writes the test meshes in tests/data/mesh/: one small model in every format hcrt reads.

The model (units of the scene): a 2 x 2 grid of quads over [0, 2] x [0, 2] whose centre
vertex is lifted by 1e-3, so that all four quads are slightly non-planar, as modellers write
them; a planar quad over [3, 4] x [0, 1]; and one degenerate face (three collinear vertices).
Formats without polygons (STL, glTF) hold the same surface as triangles: the grid as 8
triangles, the quad as 2. strip.ply holds a 3 x 1 row of unit quads as one triangle strip
with a restart (-1) and joining triangles of no area.

Run from anywhere: python3 tests/data/make_meshes.py
"""
import base64
import json
import os
import struct

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mesh")
LIFT = 1e-3

VERTS = [(x, y, LIFT if (x, y) == (1, 1) else 0.0) for y in range(3) for x in range(3)]
VERTS += [(3, 0, 0), (4, 0, 0), (4, 1, 0), (3, 1, 0)]        # planar quad: 9..12
VERTS += [(5, 0, 0), (6, 0, 0), (7, 0, 0)]                    # collinear: 13..15
GRID_QUADS = [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]
FACES = GRID_QUADS + [(9, 10, 11, 12), (13, 14, 15)]
TRIANGLES = [t for a, b, c, d in GRID_QUADS + [(9, 10, 11, 12)] for t in ((a, b, c), (a, c, d))]
TRIANGLES += [(13, 14, 15)]


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(data)


def obj():
    lines = ["# hcrt test mesh: non-planar quads, a planar quad, a degenerate face"]
    lines += ["v %r %r %r" % v for v in VERTS]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in FACES]
    write("grid.obj", "\n".join(lines) + "\n")


def ply_header(fmt, extra=""):
    return ("ply\nformat %s 1.0\ncomment hcrt test mesh\nelement vertex %d\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element face %d\nproperty list uchar int vertex_indices\n%send_header\n"
            % (fmt, len(VERTS), len(FACES), extra))


def ply():
    text = ply_header("ascii")
    text += "".join("%r %r %r\n" % v for v in VERTS)
    text += "".join("%d %s\n" % (len(f), " ".join(map(str, f))) for f in FACES)
    write("grid_ascii.ply", text)
    for fmt, end in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
        data = ply_header(fmt).encode()
        for v in VERTS:
            data += struct.pack(end + "3f", *v)
        for f in FACES:
            data += struct.pack(end + "B%di" % len(f), len(f), *f)
        write("grid_%s.ply" % ("le" if end == "<" else "be"), data)
    # A row of three unit quads as one strip of 6 triangles, all facing +z: a restart (-1)
    # after the first quad, then a vertex given three times (two joining triangles of no
    # area, which keep the winding's parity) before the other two.
    strip_verts = [(x, y, 0) for x in range(4) for y in (0, 1)]
    strip = [1, 0, 3, 2, -1, 3, 3, 3, 2, 5, 4, 7, 6]
    text = ("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
            "property float z\nelement tristrips 1\nproperty list int int vertex_indices\n"
            "end_header\n" % len(strip_verts))
    text += "".join("%r %r %r\n" % v for v in strip_verts)
    text += "%d %s\n" % (len(strip), " ".join(map(str, strip)))
    write("strip.ply", text)


def stl():
    lines = ["solid grid"]
    for t in TRIANGLES:
        lines += ["  facet normal 0 0 1", "    outer loop"]
        lines += ["      vertex %r %r %r" % VERTS[i] for i in t]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid grid")
    write("grid_ascii.stl", "\n".join(lines) + "\n")
    data = b"binary STL written by hcrt's make_meshes.py".ljust(80, b" ")
    data += struct.pack("<I", len(TRIANGLES))
    for t in TRIANGLES:
        data += struct.pack("<3f", 0, 0, 1)
        for i in t:
            data += struct.pack("<3f", *VERTS[i])
        data += b"\0\0"
    write("grid_binary.stl", data)


def gltf():
    """Two primitives of one mesh, placed by a parent node's translation and a child's scale:
    the grid, diffuse (0.5, 0.25, 0.125), and the planar quad, emitting 2 (emissive factor 1
    times KHR_materials_emissive_strength 2)."""
    grid = [t for t in TRIANGLES[:8]]
    quad = [t for t in TRIANGLES[8:10]]
    positions = b"".join(struct.pack("<3f", *v) for v in VERTS)
    idx_grid = b"".join(struct.pack("<3H", *t) for t in grid)
    idx_quad = b"".join(struct.pack("<3I", *t) for t in quad)
    blob = positions + idx_grid + idx_quad
    lo = [min(v[k] for v in VERTS) for k in range(3)]
    hi = [max(v[k] for v in VERTS) for k in range(3)]
    doc = {
        "asset": {"version": "2.0", "generator": "hcrt make_meshes.py"},
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"translation": [0, 0, 5], "children": [1]}, {"mesh": 0, "scale": [1, 1, 1]}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0}, "indices": 1, "material": 0, "mode": 4},
            {"attributes": {"POSITION": 0}, "indices": 2, "material": 1}]}],
        "materials": [
            {"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 0.125, 1]}},
            {"name": "lamp", "emissiveFactor": [1, 1, 1],
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2}}}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(VERTS), "type": "VEC3",
             "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5123, "count": 3 * len(grid), "type": "SCALAR"},
            {"bufferView": 2, "componentType": 5125, "count": 3 * len(quad), "type": "SCALAR"}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(positions)},
            {"buffer": 0, "byteOffset": len(positions), "byteLength": len(idx_grid)},
            {"buffer": 0, "byteOffset": len(positions) + len(idx_grid),
             "byteLength": len(idx_quad)}],
        "buffers": [{"byteLength": len(blob)}],
    }
    text = dict(doc)
    text["buffers"] = [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64,"
                        + base64.b64encode(blob).decode()}]
    write("grid.gltf", json.dumps(text, indent=1) + "\n")
    chunk = json.dumps(doc).encode()
    chunk += b" " * (-len(chunk) % 4)
    blob += b"\0" * (-len(blob) % 4)
    glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(chunk) + 8 + len(blob))
    glb += struct.pack("<I4s", len(chunk), b"JSON") + chunk
    glb += struct.pack("<I4s", len(blob), b"BIN\0") + blob
    write("grid.glb", glb)


if __name__ == "__main__":
    os.makedirs(HERE, exist_ok=True)
    obj()
    ply()
    stl()
    gltf()
