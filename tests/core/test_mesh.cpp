// Mesh files in every format: the test models of tests/data/make_meshes.py load to the same
// surface, non-planar faces are triangulated, degenerate ones skipped with one warning, and
// every bad value is one message naming the file and the place in it.

#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mesh/mesh.h"
#include "core/polygon.h"
#include "core/scene/scene_loader.h"

using namespace hcrt;
using nlohmann::json;

namespace {

json scene_with_mesh(const std::string& file, bool with_material = true) {
    json j = json::parse(R"({
      "camera": {"eye": [0, 0, -5], "look_at": [0, 0, 0], "fov": 40, "resolution": [64, 48]},
      "materials": {"white": {"diffuse": [0.5, 0.5, 0.5]}, "lamp": {"emission": [4, 4, 4]}},
      "objects": [{"type": "polygon", "material": "lamp",
                   "vertices": [[0, 0, 9], [1, 0, 9], [1, 1, 9]]}]})");
    json mesh = {{"type", "mesh"}, {"file", file}};
    if (with_material) mesh["material"] = "white";
    j["objects"].push_back(mesh);
    return j;
}

Scene load_from(const std::filesystem::path& folder, const json& j) {
    return load_scene_from_text(j.dump(), "test.json", folder);
}

Scene load(const json& j) {
    return load_from(HCRT_TEST_DATA_DIR, j);
}

double polygon_area(const Scene& s, int p) {
    std::vector<Vec3> v;
    for (int i = 0; i < s.polygons[p].vertex_count; ++i)
        v.push_back(s.polygon_vertex(p, i));
    return fit_plane(v).area;
}

struct MeshSummary {
    int polygons = 0;
    double area = 0;
    int quads = 0;  // polygons kept whole with 4 vertices
    bool all_face_up = true;
};

MeshSummary summarize(const Scene& s) {
    const Object& o = s.objects.back();
    MeshSummary m;
    m.polygons = o.polygon_count;
    for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p) {
        m.area += polygon_area(s, p);
        m.quads += s.polygons[p].vertex_count == 4;
        m.all_face_up &= s.polygons[p].normal.z > 0.99;
    }
    return m;
}

// A scratch folder of its own per test process, removed when it exits.
struct Scratch {
    std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("hcrt_test_mesh_" + std::to_string(::getpid()));
    Scratch() { std::filesystem::create_directories(path); }
    ~Scratch() {
        std::error_code ignored;
        std::filesystem::remove_all(path, ignored);
    }
};

std::filesystem::path scratch() {
    static const Scratch folder;
    return folder.path;
}

std::filesystem::path write_file(const std::string& name, const std::string& bytes) {
    const auto path = scratch() / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

std::string error_of_mesh(const std::string& name, const std::string& bytes) {
    write_file(name, bytes);
    try {
        load_from(scratch(), scene_with_mesh(name));
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

constexpr double kGridArea = 4.0 + 1.0;  // the lifted 2 x 2 grid (to 1e-6) and the quad

}  // namespace

TEST_CASE("meshes: every format gives the same surface") {
    struct Case {
        const char* file;
        int polygons;     // the 4 non-planar quads as 8 triangles, and the planar quad
        int quads;        // the planar quad kept whole where the format has polygons
        bool degenerate;  // the file holds the degenerate face
    };
    const Case cases[] = {
        {"mesh/grid.obj", 9, 1, true},        {"mesh/grid_ascii.ply", 9, 1, true},
        {"mesh/grid_le.ply", 9, 1, true},     {"mesh/grid_be.ply", 9, 1, true},
        {"mesh/grid_ascii.stl", 10, 0, true}, {"mesh/grid_binary.stl", 10, 0, true},
        {"mesh/grid.gltf", 10, 0, false},     {"mesh/grid.glb", 10, 0, false},
    };
    for (const Case& c : cases) {
        CAPTURE(c.file);
        const Scene s = load(scene_with_mesh(c.file));
        const MeshSummary m = summarize(s);
        CHECK(m.polygons == c.polygons);
        CHECK(m.quads == c.quads);
        CHECK(m.area == doctest::Approx(kGridArea).epsilon(1e-6));
        CHECK(m.all_face_up);
        if (c.degenerate) {
            REQUIRE(s.warnings.size() == 1);
            CHECK(s.warnings[0].find("1 degenerate face skipped") != std::string::npos);
        } else {
            CHECK(s.warnings.empty());
        }
    }
}

TEST_CASE("meshes: a non-planar quad becomes two triangles with IDs of their own") {
    const Scene s = load(scene_with_mesh("mesh/grid.obj"));
    const Object& o = s.objects.back();
    int triangles = 0;
    for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p) {
        if (s.polygons[p].vertex_count != 3) continue;
        ++triangles;
        // Each triangle is its own polygon, with the file's vertices; between them, the two
        // triangles of each quad span it (the areas, checked above, add up).
        CHECK(s.polygons[p].triangle_count == 1);
        for (int i = 0; i < 3; ++i) {
            const Vec3 v = s.polygon_vertex(p, i);
            CHECK((v.z == 0.0 || glm::length(v - Vec3(1, 1, 1e-3)) < 1e-9));
        }
    }
    CHECK(triangles == 8);
}

TEST_CASE("meshes: a PLY triangle strip, with a restart and joining triangles") {
    const Scene s = load(scene_with_mesh("mesh/strip.ply"));
    const MeshSummary m = summarize(s);
    CHECK(m.polygons == 6);
    CHECK(m.area == doctest::Approx(3.0));
    CHECK(m.all_face_up);  // every other triangle turned over keeps the strip's winding
    CHECK(s.warnings.empty());
}

TEST_CASE("meshes: glTF node transforms, base colour and emission") {
    const Scene s = load(scene_with_mesh("mesh/grid.glb", false));
    const Object& o = s.objects.back();
    REQUIRE(o.polygon_count == 10);
    for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p)
        CHECK(s.polygon_vertex(p, 0).z == doctest::Approx(5.0).epsilon(1e-3));
    const Material& paint = s.material_of(o.first_polygon);
    CHECK(paint.diffuse == Rgb(0.5, 0.25, 0.125));
    CHECK(!paint.is_emitter());
    const Material& lamp = s.material_of(o.first_polygon + 8);
    CHECK(lamp.emission == Rgb(2.0));
    CHECK(s.emitters.size() == 1 + 2);
}

TEST_CASE("meshes: the extension picks the format, and content must match it") {
    const std::string ply = "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n";
    CHECK(error_of_mesh("a.obj", ply).find("a.obj: the file is a PLY mesh, not an OBJ mesh") !=
          std::string::npos);
    CHECK(error_of_mesh("b.glb", "{}").find("b.glb: the file is JSON text, not a binary glTF") !=
          std::string::npos);
    CHECK(error_of_mesh("c.ply", "v 0 0 0\n").find("c.ply: line 1: not a PLY file") !=
          std::string::npos);
    CHECK(error_of_mesh("d.3ds", "x").find("objects[1].file: unknown mesh extension '.3ds'") !=
          std::string::npos);
}

TEST_CASE("meshes: bad values are one message with the file and line") {
    struct Case {
        const char* name;
        std::string bytes;
        const char* expected;
    };
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    const std::string ply_head =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::string binary_ply =
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
        "property float y\nproperty float z\nelement face 2\n"
        "property list uchar int vertex_indices\nend_header\n";
    binary_ply += std::string(36, '\0');                         // three vertices at the origin
    binary_ply += std::string("\3", 1) + std::string(12, '\0');  // face 1
    binary_ply += std::string("\3", 1) + std::string(4, '\0');   // face 2, cut short
    std::string short_stl(84 + 50 + 7, '\0');
    short_stl[80] = 1;
    const Case cases[] = {
        {"nan.obj", "v nan 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
         "nan.obj: line 1: the coordinate 'nan' is not a finite number"},
        {"inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n",
         "inf.obj: line 2: the coordinate '1e999' is not a finite number"},
        {"overflow.obj", tri + "f 1 2 99999999999999999999\n",
         "overflow.obj: line 4: the vertex index 99999999999999999999 is out of range"},
        {"past.obj", tri + "f 1 2 9\n",
         "past.obj: line 4: the vertex index 9 is out of range (the file has 3 vertices)"},
        {"relative.obj", tri + "f -1 -2 -4\n",
         "relative.obj: line 4: the vertex index -4 is out of range"},
        {"two.obj", tri + "f 1 2\n",
         "two.obj: line 4: a face needs at least 3 vertices, this one has 2"},
        {"nan.ply", ply_head + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n",
         "nan.ply: line 11: the coordinate y is not a finite number"},
        {"index.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
         "index.ply: line 13: the vertex index 3 is out of range (the file has 3 vertices)"},
        // Found by fuzz_ply: messages converted numbers too large for an integer to one.
        {"huge_index.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7.5e49\n",
         "huge_index.ply: line 13: '7.5e49' is out of range for its type (-2147483648 to "
         "2147483647)"},
        {"huge_count.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n1e30 0 1 2\n",
         "huge_count.ply: line 13: '1e30' is out of range for its type (0 to 255)"},
        {"two.ply", ply_head + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
         "two.ply: line 13: a face needs at least 3 vertices, this one has 2"},
        {"cut.ply", binary_ply, "cut.ply: face 2 (byte"},
        {"count.ply",
         "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
         "end_header\n",
         "count.ply: line 3: the element 'vertex' claims 4000000000 entries"},
        // Found by fuzz_ply: an element of no properties and a huge count read nothing for
        // ever.
        {"empty_element.ply", "ply\nformat ascii 1.0\nelement fact 67777777777777\nend_header\n",
         "empty_element.ply: line 3: the element 'fact' has 67777777777777 entries but no "
         "properties"},
        {"nan.stl",
         "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 inf 0\n"
         "vertex 0 1 0\nendloop\nendfacet\nendsolid\n",
         "nan.stl: line 5: the coordinate 'inf' is not a finite number"},
        {"short.stl", short_stl, "short.stl: a binary STL of 1 triangles is 134 bytes"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.name);
        const std::string message = error_of_mesh(c.name, c.bytes);
        CHECK_MESSAGE(message.find(c.expected) != std::string::npos, message);
    }
}

TEST_CASE("meshes: glTF accessors are checked against their buffers") {
    std::ifstream in(std::string(HCRT_TEST_DATA_DIR) + "/mesh/grid.gltf");
    json doc = json::parse(in);
    json bad_index = doc;
    bad_index["accessors"][1]["count"] = 1000;
    CHECK(error_of_mesh("long.gltf", bad_index.dump())
              .find("long.gltf: accessors[1]: the accessor runs past the end of its buffer") !=
          std::string::npos);
    json cycle = doc;
    cycle["nodes"][1]["children"] = json::array({0});
    CHECK(error_of_mesh("cycle.gltf", cycle.dump()).find("(a cycle?)") != std::string::npos);
    json missing = doc;
    missing["buffers"][0]["uri"] = "nothing.bin";
    CHECK(error_of_mesh("missing.gltf", missing.dump()).find("nothing.bin") != std::string::npos);
}

TEST_CASE("meshes: only regular files are read") {
    // An empty regular file is read, and is a mesh without faces.
    const std::string empty = error_of_mesh("zero.obj", "");
    CHECK(empty.find("the mesh has no faces") != std::string::npos);
    // /dev/zero itself, through a link named like a mesh.
    const auto link = scratch() / "dev.obj";
    std::filesystem::remove(link);
    std::filesystem::create_symlink("/dev/zero", link);
    std::string message;
    try {
        load_from(scratch(), scene_with_mesh("dev.obj"));
    } catch (const InputError& e) {
        message = e.what();
    }
    CHECK_MESSAGE(message.find("dev.obj: the mesh file is a character device; only regular "
                               "files are read") != std::string::npos,
                  message);
    std::filesystem::create_directories(scratch() / "folder.obj");
    try {
        message.clear();
        load_from(scratch(), scene_with_mesh("folder.obj"));
    } catch (const InputError& e) {
        message = e.what();
    }
    CHECK_MESSAGE(message.find("folder.obj: the mesh file is a folder") != std::string::npos,
                  message);
    const auto loop = scratch() / "loop.obj";
    std::filesystem::remove(loop);
    std::filesystem::create_symlink(loop, loop);
    try {
        message.clear();
        load_from(scratch(), scene_with_mesh("loop.obj"));
    } catch (const InputError& e) {
        message = e.what();
    }
    CHECK_MESSAGE(
        message.find("loop.obj: the mesh file is a symbolic link loop") != std::string::npos,
        message);
}
