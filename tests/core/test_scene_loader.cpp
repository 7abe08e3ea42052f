#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/polygon.h"
#include "core/scene/scene_loader.h"

using namespace hcrt;
using nlohmann::json;

namespace {

json minimal_scene() {
    return json::parse(R"({
      "camera": {"eye": [0, 0, -5], "look_at": [0, 0, 0], "fov": 40, "resolution": [64, 48]},
      "materials": {"white": {"diffuse": [0.5, 0.5, 0.5]},
                    "lamp": {"emission": [4, 4, 4]}},
      "objects": [
        {"type": "polygon", "material": "white",
         "vertices": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]},
        {"type": "polygon", "material": "lamp",
         "vertices": [[-0.2, 2, -0.2], [0.2, 2, -0.2], [0.2, 2, 0.2], [-0.2, 2, 0.2]]}
      ]})");
}

Scene load(const json& j, std::span<const SceneOverride> overrides = {}) {
    return load_scene_from_text(j.dump(), "test.json", HCRT_TEST_DATA_DIR, overrides);
}

// Loads and returns the error's message ("" if it loaded).
std::string error_of(const json& j, std::span<const SceneOverride> overrides = {}) {
    try {
        load(j, overrides);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

std::string error_of_text(const std::string& text) {
    try {
        load_scene_from_text(text, "test.json", HCRT_TEST_DATA_DIR);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST_CASE("a minimal scene loads with its defaults") {
    const Scene s = load(minimal_scene());
    CHECK(s.camera.width == 64);
    CHECK(s.camera.height == 48);
    CHECK(s.polygons.size() == 2);
    CHECK(s.triangles.size() == 4);
    CHECK(s.emitters == std::vector<int>{1});
    CHECK(s.render.hemicube == 32);
    CHECK(s.render.form_factors == FormFactorRule::exact);
    CHECK(s.polygons[0].normal.z == doctest::Approx(1.0));
    for (const Triangle& t : s.triangles)
        CHECK(s.polygons[t.polygon].object == static_cast<int>(t.polygon));
}

TEST_CASE("every render key is read and can be overridden") {
    // Every key of the loader's table, each set to a value other than its default.
    json j = minimal_scene();
    j["render"] = json::parse(R"({"integrator": "exact", "hemicube": 64, "light_directed": false,
        "emitter_resolution": 24, "emitter_outline": "sampled", "form_factors": "centre",
        "xy_jitter": true, "orientation_jitter": true, "adaptive_depth": 2,
        "adaptive_threshold": 0.02, "adaptive_measure": "linear", "grid": 2,
        "reflection_depth": 3, "clip": 1.5, "seed": 9, "box": 32, "offset": 1e-5,
        "indirect": "radiosity", "patch_size": 0.25, "radiosity_tolerance": 1e-4,
        "gather_hemicube": 16, "irradiance_cache": false, "irradiance_accuracy": 0.3,
        "irradiance_hemicube": 24, "irradiance_min_spacing": 4, "irradiance_max_spacing": 64})");
    for (const std::string_view key : render_keys())
        CHECK_MESSAGE(j["render"].contains(std::string(key)), "the test sets no '" << key << "'");
    CHECK(j["render"].size() == render_keys().size());
    const Scene s = load(j);
    const RenderSettings d;
    CHECK(s.render.integrator == IntegratorKind::exact);
    CHECK(s.render.hemicube == 64);
    CHECK(s.render.light_directed != d.light_directed);
    CHECK(s.render.emitter_resolution == 24);
    CHECK(s.render.exact_outline != d.exact_outline);
    CHECK(s.render.form_factors == FormFactorRule::centre);
    CHECK(s.render.xy_jitter);
    CHECK(s.render.orientation_jitter);
    CHECK(s.render.adaptive_depth == 2);
    CHECK(s.render.adaptive_threshold == 0.02);
    CHECK(s.render.adaptive_measure == AdaptiveMeasure::linear);
    CHECK(s.render.grid == 2);
    CHECK(s.render.reflection_depth == 3);
    CHECK(s.render.clip == 1.5);
    CHECK(s.render.seed == 9);
    CHECK(s.render.box == 32);
    CHECK(s.render.offset_share == 1e-5);
    CHECK(s.render.indirect == IndirectKind::radiosity);
    CHECK(s.render.patch_size == 0.25);
    CHECK(s.render.radiosity_tolerance == 1e-4);
    CHECK(s.render.gather_hemicube == 16);
    CHECK(s.render.irradiance_cache != d.irradiance_cache);
    CHECK(s.render.irradiance_accuracy == 0.3);
    CHECK(s.render.irradiance_hemicube == 24);
    CHECK(s.render.irradiance_min_spacing == 4);
    CHECK(s.render.irradiance_max_spacing == 64);

    const std::vector<SceneOverride> o = {{"render.hemicube", "16"},
                                          {"render.integrator", "hemicube"},
                                          {"render.xy_jitter", "false"},
                                          {"render.irradiance_accuracy", "0.05"},
                                          {"camera.fov", "60"}};
    const Scene t = load(j, o);
    CHECK(t.render.hemicube == 16);
    CHECK(t.render.integrator == IntegratorKind::hemicube);
    CHECK_FALSE(t.render.xy_jitter);
    CHECK(t.render.irradiance_accuracy == 0.05);
    CHECK(t.camera.fov_deg == 60.0);
}

TEST_CASE("the irradiance cache's spacings are powers of two, the minimum at most the maximum") {
    json j = minimal_scene();
    j["render"] = json::parse(R"({"irradiance_min_spacing": 3})");
    CHECK_THROWS_WITH(
        load(j),
        doctest::Contains("render.irradiance_min_spacing: the spacing must be a power of two"));
    j["render"] = json::parse(R"({"irradiance_min_spacing": 8, "irradiance_max_spacing": 4})");
    CHECK_THROWS_WITH(load(j),
                      doctest::Contains("render.irradiance_min_spacing: the irradiance cache's "
                                        "minimum spacing (8) is above its maximum (4)"));
    j["render"] = json::parse(R"({"irradiance_max_spacing": 1})");
    CHECK_THROWS_WITH(load(j),
                      doctest::Contains("render.irradiance_max_spacing: the irradiance cache's "
                                        "minimum spacing (2) is above its maximum (1)"));
    j["render"] = json::parse(R"({"irradiance_hemicube": 13})");
    CHECK_THROWS_WITH(load(j), doctest::Contains("must be even"));
}

TEST_CASE("materials: gloss and frustum map to each other") {
    json j = minimal_scene();
    j["materials"]["glossy"] =
        json::parse(R"({"diffuse": [0.2, 0.2, 0.2], "specular": [0.5, 0.5, 0.5], "gloss": 100})");
    j["materials"]["fuzzy"] =
        json::parse(R"({"specular": [0.5, 0.5, 0.5], "frustum": {"angle": 20, "resolution": 7}})");
    j["materials"]["mirror"] = json::parse(R"({"specular": [0.9, 0.9, 0.9]})");
    j["materials"]["both"] = json::parse(R"({"emission": [1, 2, 3], "two_sided": true})");
    const Scene s = load(j);
    auto find = [&](const std::string& n) {
        for (const Material& m : s.materials)
            if (m.name == n) return m;
        FAIL("no material " << n);
        return Material{};
    };
    const Material g = find("glossy");
    CHECK(g.frustum_resolution == 5);
    CHECK(std::pow(std::cos(0.5 * g.frustum_angle), g.lobe_exponent) == doctest::Approx(0.01));
    const Material f = find("fuzzy");
    CHECK(f.frustum_resolution == 7);
    CHECK(f.frustum_angle == doctest::Approx(radians(20)));
    CHECK(std::pow(std::cos(0.5 * f.frustum_angle), f.lobe_exponent) == doctest::Approx(0.01));
    CHECK(find("mirror").frustum_resolution == 1);
    CHECK(find("both").two_sided);
    CHECK(find("both").is_emitter());
}

TEST_CASE("object types: polyhedron, box, sphere, cylinder, transforms") {
    json j = minimal_scene();
    j["objects"] = json::parse(R"([
      {"type": "polyhedron", "material": "white", "name": "tetra",
       "vertices": [[1, 1, 1], [-1, -1, 1], [-1, 1, -1], [1, -1, -1]],
       "faces": [[0, 1, 3], [0, 2, 1], [0, 3, 2], [1, 2, 3]]},
      {"type": "box", "material": "white", "min": [0, 0, 0], "max": [1, 2, 3],
       "transform": [{"scale": 2}, {"rotate": {"axis": [0, 1, 0], "angle": 90}}, {"translate": [10, 0, 0]}]},
      {"type": "sphere", "material": "white", "center": [0, 5, 0], "radius": 2, "tessellation": 16},
      {"type": "cylinder", "material": "white", "base": [0, 0, 5], "top": [0, 3, 5], "radius": 1, "tessellation": 12},
      {"type": "box", "material": "white", "min": [0, 0, 0], "max": [1, 1, 1],
       "transform": {"matrix": [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}
    ])");
    const Scene s = load(j);
    REQUIRE(s.objects.size() == 5);
    CHECK(s.objects[0].name == "tetra");
    CHECK(s.objects[1].name == "objects[1]");
    // Every closed object's polygons face outward: normal away from the object's centre.
    for (const Object& o : s.objects) {
        Aabb box;
        for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p) {
            for (int k = 0; k < s.polygons[p].vertex_count; ++k)
                box.extend(s.polygon_vertex(p, k));
        }
        for (int p = o.first_polygon; p < o.first_polygon + o.polygon_count; ++p) {
            Vec3 c(0.0);
            for (int k = 0; k < s.polygons[p].vertex_count; ++k)
                c += s.polygon_vertex(p, k);
            c /= double(s.polygons[p].vertex_count);
            CHECK(glm::dot(s.polygons[p].normal, c - box.centre()) > 0.0);
        }
    }
    // The box: scaled by 2, turned 90 degrees about y (x -> -z), moved by 10 in x.
    Aabb b;
    for (int p = s.objects[1].first_polygon; p < s.objects[1].first_polygon + 6; ++p) {
        for (int k = 0; k < 4; ++k)
            b.extend(s.polygon_vertex(p, k));
    }
    CHECK(b.lo.x == doctest::Approx(10.0));
    CHECK(b.hi.x == doctest::Approx(16.0));
    CHECK(b.hi.y == doctest::Approx(4.0));
    CHECK(b.lo.z == doctest::Approx(-2.0));
    CHECK(s.objects[2].shape == ShapeKind::sphere);
    CHECK(s.objects[2].polygon_count == 16 * 8);
    CHECK(s.objects[3].shape == ShapeKind::cylinder);
    CHECK(s.objects[3].polygon_count == 12 + 2);
    // Sphere facets are inscribed: every vertex lies on the exact sphere.
    for (int p = s.objects[2].first_polygon;
         p < s.objects[2].first_polygon + s.objects[2].polygon_count; ++p) {
        for (int k = 0; k < s.polygons[p].vertex_count; ++k) {
            CHECK(glm::length(s.polygon_vertex(p, k) - Vec3(0, 5, 0)) == doctest::Approx(2.0));
        }
    }
}

TEST_CASE("triangles are tagged with their polygon and cover its area") {
    json j = minimal_scene();
    j["objects"].push_back(json::parse(R"({"type": "polygon", "material": "white",
        "vertices": [[0, 0, 3], [4, 0, 3], [4, 1, 3], [1, 1, 3], [1, 3, 3], [4, 3, 3], [4, 4, 3], [0, 4, 3]]})"));
    const Scene s = load(j);
    const Polygon& c = s.polygons.back();
    CHECK(c.triangle_count == 6);
    double area = 0.0;
    for (int t = c.first_triangle; t < c.first_triangle + c.triangle_count; ++t) {
        const Triangle& tri = s.triangles[t];
        CHECK(tri.polygon == s.polygons.size() - 1);
        area += 0.5 * glm::length(glm::cross(s.positions[tri.v[1]] - s.positions[tri.v[0]],
                                             s.positions[tri.v[2]] - s.positions[tri.v[0]]));
    }
    CHECK(area == doctest::Approx(16.0 - 6.0));
}

TEST_CASE("OBJ meshes load with their MTL materials") {
    json j = minimal_scene();
    j["objects"].push_back(json::parse(R"({"type": "mesh", "file": "quad_lamp.obj"})"));
    const Scene s = load(j);
    const Object& mesh = s.objects.back();
    CHECK(mesh.polygon_count == 3);
    const Material& grey = s.material_of(mesh.first_polygon);
    CHECK(grey.diffuse.x == doctest::Approx(0.6));
    CHECK(grey.specular.x == doctest::Approx(0.25));
    CHECK(grey.lobe_exponent == doctest::Approx(50));
    const Material& lamp = s.material_of(mesh.first_polygon + 2);
    CHECK(lamp.emission.y == doctest::Approx(5.0));
    CHECK(s.emitters.size() == 2);

    json k = minimal_scene();
    k["objects"].push_back(
        json::parse(R"({"type": "mesh", "file": "quad_lamp.obj", "material": "white",
        "transform": {"translate": [0, 0, 1]}})"));
    const Scene t = load(k);
    CHECK(t.material_of(t.objects.back().first_polygon).name == "white");
    CHECK(t.emitters.size() == 1);
}

TEST_CASE("bad input: one message naming the file and where") {
    struct Case {
        const char* name;
        std::function<void(json&)> mutate;
        const char* fragment;
    };
    const std::vector<Case> cases = {
        {"wrong type", [](json& j) { j["camera"]["fov"] = "wide"; },
         "test.json: camera.fov: expected a number, got a string"},
        {"missing key", [](json& j) { j["camera"].erase("eye"); },
         "camera: missing required key 'eye'"},
        {"unknown key", [](json& j) { j["objects"][0]["vertexes"] = j["objects"][0]["vertices"]; },
         "objects[0].vertexes: unknown key 'vertexes' (did you mean 'vertices'?)"},
        {"unknown top key", [](json& j) { j["materails"] = json::object(); },
         "unknown key 'materails' (did you mean 'materials'?)"},
        {"unknown render key", [](json& j) { j["render"]["hemicub"] = 32; },
         "render.hemicub: unknown key 'hemicub' (did you mean 'hemicube'?)"},
        {"infinite number",
         [](json& j) { j["camera"]["eye"][0] = std::numeric_limits<double>::infinity(); },
         "camera.eye[0]"},
        {"too few vertices",
         [](json& j) { j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1,0,0]]"); },
         "objects[0].vertices: expected at least 3 vertices, got 2"},
        {"zero area",
         [](json& j) { j["objects"][0]["vertices"] = json::parse("[[0,0,0],[1,0,0],[2,0,0]]"); },
         "objects[0].vertices: the polygon has zero area"},
        {"self-intersecting",
         [](json& j) {
             j["objects"][0]["vertices"] = json::parse("[[0,0,0],[2,2,0],[2,0,0],[0,1,0]]");
         },
         "intersects itself"},
        {"non-planar Cornell red wall",
         [](json& j) {
             j["objects"][0]["vertices"] =
                 json::parse("[[552.8,0,0],[549.6,0,559.2],[556,548.8,559.2],[556,548.8,0]]");
         },
         "objects[0].vertices: the polygon is not planar: vertex"},
        {"unknown material", [](json& j) { j["objects"][0]["material"] = "whte"; },
         "objects[0].material: unknown material 'whte' (did you mean 'white'?)"},
        {"missing OBJ",
         [](json& j) {
             j["objects"].push_back(
                 json::parse(R"({"type":"mesh","file":"nope.obj","material":"white"})"));
         },
         "objects[2].file: the mesh file"},
        {"resolution 0", [](json& j) { j["camera"]["resolution"] = json::parse("[0, 10]"); },
         "camera.resolution[0]: 0 is out of range (1 to 16384)"},
        {"resolution negative",
         [](json& j) { j["camera"]["resolution"] = json::parse("[10, -4]"); },
         "camera.resolution[1]: -4 is out of range"},
        {"resolution 10^6",
         [](json& j) { j["camera"]["resolution"] = json::parse("[1000000, 10]"); },
         "camera.resolution[0]: 1000000 is out of range"},
        {"resolution fractional",
         [](json& j) { j["camera"]["resolution"] = json::parse("[10.5, 10]"); },
         "expected an integer"},
        {"up parallel to view", [](json& j) { j["camera"]["up"] = json::parse("[0, 0, 1]"); },
         "camera.up: the up vector is parallel to the view direction"},
        {"eye equals look_at", [](json& j) { j["camera"]["look_at"] = j["camera"]["eye"]; },
         "camera.look_at: look_at is the same point as eye"},
        {"hemicube odd", [](json& j) { j["render"]["hemicube"] = 33; },
         "render.hemicube: the hemi-cube resolution must be even"},
        {"hemicube huge", [](json& j) { j["render"]["hemicube"] = 100000; },
         "render.hemicube: 100000 is out of range (8 to 512)"},
        {"unknown type", [](json& j) { j["objects"][0]["type"] = "polygn"; },
         "objects[0].type: 'polygn' is not one of"},
        {"face index out of range",
         [](json& j) {
             j["objects"][0] = json::parse(
                 R"({"type":"polyhedron","material":"white","vertices":[[0,0,0],[1,0,0],[0,1,0],[0,0,1]],"faces":[[0,1,9]]})");
         },
         "objects[0].faces[0][2]: 9 is out of range (0 to 3)"},
        {"reflectance above 1",
         [](json& j) { j["materials"]["white"]["diffuse"] = json::parse("[1.5, 0, 0]"); },
         "materials.white.diffuse[0]: 1.5 is out of range (0 to 1)"},
        {"negative emission",
         [](json& j) { j["materials"]["lamp"]["emission"] = json::parse("[-1, 0, 0]"); },
         "materials.lamp.emission[0]"},
        {"no objects", [](json& j) { j["objects"] = json::array(); },
         "objects: the scene has no objects"},
        {"singular transform",
         [](json& j) { j["objects"][0]["transform"] = json::parse(R"({"scale": [1, 0, 1]})"); },
         "objects[0].transform.scale: a scale factor of 0"},
        {"gloss without specular", [](json& j) { j["materials"]["white"]["gloss"] = 10; },
         "materials.white: 'gloss' and 'frustum' need"},
        {"fov out of range", [](json& j) { j["camera"]["fov"] = 180; },
         "camera.fov: the field of view must be"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.name);
        json j = minimal_scene();
        c.mutate(j);
        const std::string message = error_of(j);
        CHECK_MESSAGE(message.find(c.fragment) != std::string::npos, message);
        CHECK(message.rfind("test.json", 0) == 0);
    }
}

TEST_CASE("bad input: JSON syntax errors give a line and column") {
    const std::string message =
        error_of_text("{\n  \"camera\": {\n    \"eye\": [0, 0, -5],,\n  }\n}");
    CHECK(message.find("test.json: line 3, column") != std::string::npos);
    CHECK(message.find("syntax error") != std::string::npos);
    CHECK(error_of_text("{\"camera\": NaN}").find("test.json: line 1") != std::string::npos);
    CHECK(error_of_text("").find("test.json: line 1") != std::string::npos);
}

TEST_CASE("bad input: a number too large for a double (infinite) gives its line and column") {
    const std::string message = error_of_text("{\n  \"camera\": {\"fov\": 1e999}\n}");
    CHECK_MESSAGE(message.find("test.json: line 2, column 21: the number 1e999 is too large") !=
                      std::string::npos,
                  message);
    const std::vector<SceneOverride> huge = {{"camera.fov", "-1e400"}};
    const std::string m2 = error_of(minimal_scene(), huge);
    CHECK_MESSAGE(
        m2.find("--set camera.fov=-1e400: the number -1e400 is too large") != std::string::npos,
        m2);
}

TEST_CASE("OBJ: a degenerate face is skipped with one warning, a missing material is an error") {
    json j = minimal_scene();
    j["objects"].push_back(
        json::parse(R"({"type": "mesh", "file": "bad_face.obj", "material": "white"})"));
    const Scene s = load(j);
    CHECK(s.objects.back().polygon_count == 1);
    REQUIRE(s.warnings.size() == 1);
    CHECK(s.warnings[0].find("bad_face.obj: 1 degenerate face skipped") != std::string::npos);

    json k = minimal_scene();
    k["objects"].push_back(json::parse(R"({"type": "mesh", "file": "no_material.obj"})"));
    const std::string m2 = error_of(k);
    CHECK_MESSAGE(m2.find("no_material.obj: line 5: the face has no material") != std::string::npos,
                  m2);
}

TEST_CASE("bad input: --set names the option") {
    const json j = minimal_scene();
    const std::vector<SceneOverride> typo = {{"render.hemicub", "64"}};
    CHECK(error_of(j, typo).find(
              "--set render.hemicub=64: unknown key 'hemicub' (did you mean 'hemicube'?)") !=
          std::string::npos);
    const std::vector<SceneOverride> bad = {{"render.hemicube", "abc"}};
    CHECK(error_of(j, bad).find("--set render.hemicube=abc: expected an integer, got a string") !=
          std::string::npos);
    const std::vector<SceneOverride> section = {{"objects.x", "1"}};
    CHECK(error_of(j, section).find("only render.KEY and camera.KEY") != std::string::npos);
    CHECK_THROWS_AS(parse_override("render.hemicube"), InputError);
}

TEST_CASE("bad input: a missing or unreadable scene file") {
    CHECK_THROWS_WITH_AS(load_scene("/nonexistent/scene.json"),
                         doctest::Contains("scene.json: the scene file does not exist"),
                         InputError);
    CHECK_THROWS_WITH_AS(load_scene(HCRT_TEST_DATA_DIR), doctest::Contains("is a folder"),
                         InputError);
}
