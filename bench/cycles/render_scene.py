"""Renders an hcrt scene file with Blender's Cycles (CPU path tracing), as the reference for
interreflection (docs/benchmarks.md, "Interreflection").

    blender -b --factory-startup -P bench/cycles/render_scene.py -- SCENE.json OUT.exr \
        [--resolution WxH] [--samples N] [--bounces N] [--seed N]

Reads polygons and polyhedra (vertices, faces), boxes (min, max) and cylinders (base, top,
radius, tessellation, caps: the same faceted prism, shaded smooth, as hcrt's exact normals
are) with their materials: diffuse as a Lambertian BSDF of that albedo, emission as emitted
radiance on the polygon's front (both sides when two_sided), so that a pixel's value means
what hcrt's does (radiance, linear), each under its transform. Spheres and meshes are not
read: scenes that use them are refused.
The film is linear (view transform Standard), its pixel filter a box of one pixel.
"""
import json
import math
import sys

import bpy
from mathutils import Matrix, Vector


def arguments():
    argv = sys.argv[sys.argv.index("--") + 1:]
    scene, out = argv[0], argv[1]
    resolution, samples, bounces, seed = None, 256, 64, 1
    i = 2
    while i < len(argv):
        if argv[i] == "--resolution":
            resolution = [int(v) for v in argv[i + 1].lower().split("x")]
            i += 2
        elif argv[i] == "--samples":
            samples = int(argv[i + 1])
            i += 2
        elif argv[i] == "--seed":
            seed = int(argv[i + 1])
            i += 2
        elif argv[i] == "--bounces":  # diffuse bounces after the first hit; 0 is direct light
            bounces = int(argv[i + 1])
            i += 2
        else:
            raise SystemExit(f"render_scene.py: unknown argument {argv[i]}")
    return scene, out, resolution, samples, bounces, seed


def material(name, spec):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*spec.get("diffuse", [0, 0, 0]), 1)
    if "specular" in spec:
        raise SystemExit(f"render_scene.py: material {name}: specular is not exported")
    if "emission" not in spec:
        links.new(diffuse.outputs[0], output.inputs["Surface"])
        return m
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Color"].default_value = (*spec["emission"], 1)
    emission.inputs["Strength"].default_value = 1.0
    add = nodes.new("ShaderNodeAddShader")
    links.new(emission.outputs[0], add.inputs[0])
    links.new(diffuse.outputs[0], add.inputs[1])
    if spec.get("two_sided", False):
        links.new(add.outputs[0], output.inputs["Surface"])
        return m
    # Front only: the back of the polygon reflects, and emits nothing.
    geometry = nodes.new("ShaderNodeNewGeometry")
    mix = nodes.new("ShaderNodeMixShader")
    links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
    links.new(add.outputs[0], mix.inputs[1])
    links.new(diffuse.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], output.inputs["Surface"])
    return m


def box(obj):
    """The box's corners and its six faces, wound outward."""
    (x0, y0, z0), (x1, y1, z1) = obj["min"], obj["max"]
    vertices = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    # Corner index: 4 * (x is max) + 2 * (y is max) + (z is max).
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return vertices, faces, False


def cylinder(obj):
    """The inscribed prism of `tessellation` sides, with its caps, wound outward."""
    base, top = Vector(obj["base"]), Vector(obj["top"])
    radius, n = obj["radius"], obj.get("tessellation", 24)
    axis = (top - base).normalized()
    u = axis.orthogonal().normalized()
    v = axis.cross(u)
    ring = [math.cos(2 * math.pi * k / n) * u + math.sin(2 * math.pi * k / n) * v
            for k in range(n)]
    vertices = [tuple(base + radius * r) for r in ring] + [tuple(top + radius * r) for r in ring]
    faces = [(k, (k + 1) % n, n + (k + 1) % n, n + k) for k in range(n)]
    if obj.get("caps", True):
        faces += [tuple(reversed(range(n))), tuple(range(n, 2 * n))]
    return vertices, faces, True


def transform(steps):
    """The matrix of a transform's steps, applied in the order given (docs/scene-format.md)."""
    if isinstance(steps, dict):
        steps = [steps]
    m = Matrix.Identity(4)
    for step in steps:
        if "translate" in step:
            t = Matrix.Translation(Vector(step["translate"]))
        elif "rotate" in step:
            r = step["rotate"]
            t = Matrix.Rotation(math.radians(r["angle"]), 4, Vector(r["axis"]).normalized())
        elif "scale" in step:
            f = step["scale"]
            f = [f, f, f] if isinstance(f, (int, float)) else f
            t = Matrix.Diagonal((*f, 1.0))
        elif "matrix" in step:
            t = Matrix(step["matrix"])
        else:
            raise SystemExit(f"render_scene.py: transform step {step} is not exported")
        m = t @ m
    return m


def main():
    scene_path, out, resolution, samples, bounces, seed = arguments()
    data = json.load(open(scene_path))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    materials = {name: material(name, spec) for name, spec in data["materials"].items()}
    for i, obj in enumerate(data["objects"]):
        smooth = False
        if obj["type"] == "polygon":
            vertices, faces = obj["vertices"], [list(range(len(obj["vertices"])))]
        elif obj["type"] == "polyhedron":
            vertices, faces = obj["vertices"], obj["faces"]
        elif obj["type"] == "box":
            vertices, faces, smooth = box(obj)
        elif obj["type"] == "cylinder":
            vertices, faces, smooth = cylinder(obj)
        else:
            raise SystemExit(f"render_scene.py: object {i}: type {obj['type']} is not exported")
        if "transform" in obj:
            m = transform(obj["transform"])
            vertices = [tuple(m @ Vector(v)) for v in vertices]
            if m.to_3x3().determinant() < 0:  # a mirror: keep the faces wound outward
                faces = [tuple(reversed(f)) for f in faces]
        mesh = bpy.data.meshes.new(f"object{i}")
        mesh.from_pydata([tuple(v) for v in vertices], [], [tuple(f) for f in faces])
        mesh.materials.append(materials[obj["material"]])
        if smooth and obj["type"] == "cylinder":
            # The sides smooth (the caps stay flat: their normals are the axis already).
            n = obj.get("tessellation", 24)
            for k, face in enumerate(mesh.polygons):
                face.use_smooth = k < n
        scene.collection.objects.link(bpy.data.objects.new(f"object{i}", mesh))
    # The camera: eye, look_at, up, vertical field of view.
    cam = data["camera"]
    eye, at = Vector(cam["eye"]), Vector(cam["look_at"])
    up = Vector(cam.get("up", [0, 1, 0]))
    forward = (at - eye).normalized()
    right = forward.cross(up).normalized()
    true_up = right.cross(forward)
    camera_data = bpy.data.cameras.new("camera")
    camera_data.sensor_fit = "VERTICAL"
    camera_data.angle = math.radians(cam["fov"])
    camera_data.clip_start = 1e-3 * (at - eye).length
    camera_data.clip_end = 1e3 * (at - eye).length
    camera = bpy.data.objects.new("camera", camera_data)
    camera.matrix_world = Matrix(((right.x, true_up.x, -forward.x, eye.x),
                                  (right.y, true_up.y, -forward.y, eye.y),
                                  (right.z, true_up.z, -forward.z, eye.z),
                                  (0, 0, 0, 1)))
    scene.collection.objects.link(camera)
    scene.camera = camera
    width, height = resolution or cam["resolution"]
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = bounces
    scene.cycles.diffuse_bounces = bounces
    scene.cycles.glossy_bounces = 0
    scene.cycles.transmission_bounces = 0
    scene.cycles.transparent_max_bounces = 0
    scene.cycles.sample_clamp_direct = 0
    scene.cycles.sample_clamp_indirect = 0
    scene.cycles.caustics_reflective = False
    scene.cycles.caustics_refractive = False
    scene.cycles.filter_width = 1.0
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.seed = seed
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)


main()
