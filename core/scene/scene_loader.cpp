#include "core/scene/scene_loader.h"

#include <algorithm>
#include <array>
#include <bit>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

#include "core/check.h"
#include "core/file_read.h"
#include "core/mesh/mesh.h"
#include "core/polygon.h"
#include "core/scene/json_reader.h"

namespace hcrt {
namespace {

using nlohmann::json;

constexpr std::string_view kTopKeys[] = {"description", "camera", "render", "materials", "objects"};
constexpr std::string_view kCameraKeys[] = {"eye", "look_at", "up", "fov", "resolution"};
// Every key of the scene's `render` block: its name and how it is read into RenderSettings,
// with the values it may take. A new setting is a field of RenderSettings and a row here
// (and a row in docs/scene-format.md); --set render.KEY follows from this table.
struct RenderKey {
    std::string_view name;
    void (*read)(const JsonReader& value, RenderSettings& s);
};
constexpr RenderKey kRenderKeyTable[] = {
    {"integrator",
     [](const JsonReader& v, RenderSettings& s) {
         const std::string kind = v.choice(kIntegratorNames);
         s.integrator = static_cast<IntegratorKind>(
             std::find(kIntegratorNames.begin(), kIntegratorNames.end(), kind) -
             kIntegratorNames.begin());
     }},
    {"hemicube",
     [](const JsonReader& v, RenderSettings& s) {
         s.hemicube = static_cast<int>(v.integer(kMinHemicube, kMaxHemicube));
         if (s.hemicube % 2 != 0) v.fail("the hemi-cube resolution must be even");
     }},
    {"light_directed",
     [](const JsonReader& v, RenderSettings& s) { s.light_directed = v.boolean(); }},
    {"emitter_resolution",
     [](const JsonReader& v, RenderSettings& s) {
         s.emitter_resolution = static_cast<int>(v.integer(1, 1024));
     }},
    {"emitter_outline",
     [](const JsonReader& v, RenderSettings& s) {
         s.exact_outline = v.choice({"exact", "sampled"}) == "exact";
     }},
    {"form_factors",
     [](const JsonReader& v, RenderSettings& s) {
         s.form_factors = v.choice({"exact", "centre"}) == "centre" ? FormFactorRule::centre
                                                                    : FormFactorRule::exact;
     }},
    {"xy_jitter", [](const JsonReader& v, RenderSettings& s) { s.xy_jitter = v.boolean(); }},
    {"orientation_jitter",
     [](const JsonReader& v, RenderSettings& s) { s.orientation_jitter = v.boolean(); }},
    {"adaptive_depth",
     [](const JsonReader& v, RenderSettings& s) {
         s.adaptive_depth = static_cast<int>(v.integer(0, 4));
     }},
    {"adaptive_threshold",
     [](const JsonReader& v, RenderSettings& s) { s.adaptive_threshold = v.number(0.0, 1e30); }},
    {"adaptive_measure",
     [](const JsonReader& v, RenderSettings& s) {
         s.adaptive_measure = v.choice({"display", "linear"}) == "linear"
                                  ? AdaptiveMeasure::linear
                                  : AdaptiveMeasure::display;
     }},
    {"grid",
     [](const JsonReader& v, RenderSettings& s) { s.grid = static_cast<int>(v.integer(1, 16)); }},
    {"reflection_depth",
     [](const JsonReader& v, RenderSettings& s) {
         s.reflection_depth = static_cast<int>(v.integer(0, 16));
     }},
    {"clip", [](const JsonReader& v, RenderSettings& s) { s.clip = v.number(0.0, 1e30); }},
    {"seed",
     [](const JsonReader& v, RenderSettings& s) {
         s.seed = static_cast<uint64_t>(v.integer(0, int64_t{1} << 53));
     }},
    {"box",
     [](const JsonReader& v, RenderSettings& s) { s.box = static_cast<int>(v.integer(4, 1024)); }},
    {"offset",
     [](const JsonReader& v, RenderSettings& s) { s.offset_share = v.number(0.0, 1e-2); }},
    {"indirect",
     [](const JsonReader& v, RenderSettings& s) {
         s.indirect = v.choice({"none", "radiosity"}) == "radiosity" ? IndirectKind::radiosity
                                                                     : IndirectKind::none;
     }},
    {"patch_size",
     [](const JsonReader& v, RenderSettings& s) { s.patch_size = v.number(0.0, 1e30); }},
    {"radiosity_tolerance",
     [](const JsonReader& v, RenderSettings& s) { s.radiosity_tolerance = v.number(1e-9, 1.0); }},
    {"gather_hemicube",
     [](const JsonReader& v, RenderSettings& s) {
         s.gather_hemicube = static_cast<int>(v.integer(kMinHemicube, kMaxHemicube));
         if (s.gather_hemicube % 2 != 0) v.fail("the gather hemi-cube's resolution must be even");
     }},
    {"irradiance_cache",
     [](const JsonReader& v, RenderSettings& s) { s.irradiance_cache = v.boolean(); }},
    {"irradiance_accuracy",
     [](const JsonReader& v, RenderSettings& s) { s.irradiance_accuracy = v.number(0.01, 1.0); }},
    {"irradiance_hemicube",
     [](const JsonReader& v, RenderSettings& s) {
         s.irradiance_hemicube = static_cast<int>(v.integer(kMinHemicube, kMaxHemicube));
         if (s.irradiance_hemicube % 2 != 0)
             v.fail("the records' hemi-cube resolution must be even");
     }},
    {"irradiance_min_spacing",
     [](const JsonReader& v, RenderSettings& s) {
         s.irradiance_min_spacing = static_cast<int>(v.integer(1, 256));
         if (!std::has_single_bit(static_cast<unsigned>(s.irradiance_min_spacing)))
             v.fail("the spacing must be a power of two");
     }},
    {"irradiance_max_spacing",
     [](const JsonReader& v, RenderSettings& s) {
         s.irradiance_max_spacing = static_cast<int>(v.integer(1, 256));
         if (!std::has_single_bit(static_cast<unsigned>(s.irradiance_max_spacing)))
             v.fail("the spacing must be a power of two");
     }},
};

constexpr auto kRenderKeys = [] {
    std::array<std::string_view, std::size(kRenderKeyTable)> names{};
    for (size_t i = 0; i < names.size(); ++i)
        names[i] = kRenderKeyTable[i].name;
    return names;
}();
constexpr std::string_view kMaterialKeys[] = {"diffuse", "specular", "gloss",
                                              "frustum", "emission", "two_sided"};
constexpr std::string_view kObjectTypes[] = {"polygon", "polyhedron", "box",
                                             "sphere",  "cylinder",   "mesh"};

// The lobe falls to this fraction of its peak at the frustum's edge when one of the frustum's
// angle and the lobe exponent is derived from the other.
constexpr double kLobeEdgeWeight = 0.01;
constexpr int kDefaultFrustumResolution = 5;
// Radii of spheres and cylinders: facets of a sphere smaller than this have no area that
// double precision can tell from zero next to their coordinates; larger ones overflow.
constexpr double kMinRadius = 1e-30;
constexpr double kMaxRadius = 1e30;
// Spheres' and cylinders' segments around: the default and the range (a sphere needs 4).
constexpr int kDefaultTessellation = 24;
constexpr int kMinSphereTessellation = 4, kMinCylinderTessellation = 3;
constexpr int kMaxTessellation = 1024;
// The triangles a sphere and a cylinder of `segments` make, at most (rings of quads, split in
// two; a cylinder's caps are fans).
double sphere_triangles(double segments) {
    return segments * segments;
}
double cylinder_triangles(double segments) {
    return 4.0 * segments;
}
// Mesh faces of more vertices are refused: checking and triangulating one costs its square.
constexpr size_t kMaxMeshFaceVertices = 4096;

// A glossy material's reflection frustum from its lobe exponent: the frustum opens as far as
// the lobe stays above kLobeEdgeWeight of its peak, at most 90 degrees.
void set_frustum_from_gloss(Material& m, double exponent) {
    m.lobe_exponent = exponent;
    const double half = std::acos(std::pow(kLobeEdgeWeight, 1.0 / exponent));
    m.frustum_angle = std::min(2.0 * half, radians(90.0));
    m.frustum_resolution = kDefaultFrustumResolution;
}

Mat4 parse_transform_step(const JsonReader& step) {
    step.expect_object();
    step.expect_keys({"translate", "rotate", "scale", "matrix"});
    if (step.keys().size() != 1) {
        step.fail("a transform step has exactly one of 'translate', 'rotate', 'scale', 'matrix'");
    }
    Mat4 m(1.0);
    if (step.has("translate")) {
        const Vec3 t = step.at("translate").vec3();
        m[3] = Vec4(t, 1.0);
    } else if (step.has("rotate")) {
        const JsonReader r = step.at("rotate");
        r.expect_keys({"axis", "angle"});
        const Vec3 axis = r.at("axis").vec3();
        const double len = glm::length(axis);
        if (!(len > 0.0)) r.at("axis").fail("the rotation axis has zero length");
        m = glm::rotate(Mat4(1.0), radians(r.at("angle").number()), axis / len);
    } else if (step.has("scale")) {
        const JsonReader s = step.at("scale");
        const Vec3 k = s.is_number() ? Vec3(s.number()) : s.vec3();
        if (k.x == 0.0 || k.y == 0.0 || k.z == 0.0)
            s.fail("a scale factor of 0 flattens the object");
        m[0][0] = k.x;
        m[1][1] = k.y;
        m[2][2] = k.z;
    } else {
        const JsonReader rows = step.at("matrix");
        if (rows.size() != 4) rows.fail("expected 4 rows of 4 numbers");
        for (int r = 0; r < 4; ++r) {
            const JsonReader row = rows[r];
            if (row.size() != 4) row.fail("expected 4 numbers");
            for (int c = 0; c < 4; ++c)
                m[c][r] = row[c].number();
        }
        if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
            rows[3].fail("the matrix must be affine: its last row must be [0, 0, 0, 1]");
        }
    }
    return m;
}

Mat4 parse_transform(const JsonReader& obj) {
    if (!obj.has("transform")) return Mat4(1.0);
    const JsonReader t = obj.at("transform");
    Mat4 m(1.0);
    if (t.is_array()) {
        for (size_t i = 0; i < t.size(); ++i)
            m = parse_transform_step(t[i]) * m;
    } else {
        m = parse_transform_step(t);
    }
    const double det = glm::determinant(Mat3(m));
    if (!(std::abs(det) > 1e-300) || !std::isfinite(det)) t.fail("the transform is singular");
    return m;
}

class Loader {
  public:
    Loader(std::string file, std::filesystem::path base)
        : m_file(std::move(file)), m_base(std::move(base)) {
        m_scene.file = m_file;
    }

    Scene load(const json& root) {
        const JsonReader top(root, m_file);
        top.expect_object();
        top.expect_keys(kTopKeys);
        if (top.has("description")) top.at("description").string();
        read_camera(top.at("camera"));
        if (top.has("render")) read_render(top.at("render"));
        read_materials(top.at("materials"));
        const JsonReader objects = top.at("objects");
        const size_t n = objects.size();
        if (n == 0) objects.fail("the scene has no objects");
        check_tessellation_fits(objects);
        for (size_t i = 0; i < n; ++i)
            read_object(objects[i]);
        finish_scene(m_scene);
        if (m_scene.triangles.empty()) objects.fail("the scene has no polygons");
        return std::move(m_scene);
    }

  private:
    // Spheres and cylinders say how many triangles they will be before they are tessellated:
    // a scene whose curved objects alone could not be rendered in this machine's memory is
    // refused before any of them is built (the tessellation would take minutes and gigabytes
    // first). Values that are not numbers are left to the object's own checks.
    void check_tessellation_fits(const JsonReader& objects) const {
        const double physical = physical_memory_bytes();
        if (!(physical > 0)) return;
        double triangles = 0;
        for (size_t i = 0; i < objects.size(); ++i) {
            const json& o = objects[i].raw();
            if (!o.is_object() || !o.contains("type") || !o["type"].is_string()) continue;
            const std::string type = o["type"].get<std::string>();
            if (type != "sphere" && type != "cylinder") continue;
            double segments = kDefaultTessellation;
            if (o.contains("tessellation") && o["tessellation"].is_number()) {
                segments = std::clamp(o["tessellation"].get<double>(),
                                      double(kMinCylinderTessellation), double(kMaxTessellation));
            }
            triangles +=
                type == "sphere" ? sphere_triangles(segments) : cylinder_triangles(segments);
        }
        const double bytes = triangles * kLoadBytesPerTriangle;
        if (bytes > physical) {
            objects.fail("the spheres and cylinders alone make about " +
                         std::to_string(static_cast<long long>(triangles)) + " triangles, about " +
                         format_bytes(static_cast<uintmax_t>(bytes)) +
                         " to load and render, more than this machine's " +
                         format_bytes(static_cast<uintmax_t>(physical)));
        }
    }

    void read_camera(const JsonReader& c) {
        c.expect_object();
        c.expect_keys(kCameraKeys);
        Camera& cam = m_scene.camera;
        cam.eye = c.at("eye").vec3();
        cam.look_at = c.at("look_at").vec3();
        if (c.has("up")) cam.up = c.at("up").vec3();
        cam.fov_deg = c.at("fov").number();
        if (!(cam.fov_deg > 0.0 && cam.fov_deg < 180.0)) {
            c.at("fov").fail("the field of view must be between 0 and 180 degrees (exclusive)");
        }
        if (c.has("resolution")) {
            const JsonReader r = c.at("resolution");
            if (r.size() != 2) r.fail("expected [width, height]");
            cam.width = static_cast<int>(r[0].integer(1, kMaxImageSide));
            cam.height = static_cast<int>(r[1].integer(1, kMaxImageSide));
        }
        const Vec3 view = cam.look_at - cam.eye;
        if (!(glm::length(view) > 0.0)) c.at("look_at").fail("look_at is the same point as eye");
        if (!(glm::length(cam.up) > 0.0)) c.at("up").fail("the up vector has zero length");
        const double s = glm::length(glm::cross(glm::normalize(view), glm::normalize(cam.up)));
        if (!(s > 1e-6)) {
            (c.has("up") ? c.at("up") : c).fail("the up vector is parallel to the view direction");
        }
    }

    void read_render(const JsonReader& r) {
        r.expect_object();
        r.expect_keys(kRenderKeys);
        for (const RenderKey& key : kRenderKeyTable) {
            if (r.has(std::string(key.name))) key.read(r.at(std::string(key.name)), m_scene.render);
        }
        const RenderSettings& s = m_scene.render;
        if (s.irradiance_min_spacing > s.irradiance_max_spacing) {
            r.at(r.has("irradiance_min_spacing") ? "irradiance_min_spacing"
                                                 : "irradiance_max_spacing")
                .fail("the irradiance cache's minimum spacing (" +
                      std::to_string(s.irradiance_min_spacing) + ") is above its maximum (" +
                      std::to_string(s.irradiance_max_spacing) + ")");
        }
    }

    void read_materials(const JsonReader& m) {
        m.expect_object();
        for (const std::string& name : m.keys()) {
            const JsonReader mat = m.at(name);
            mat.expect_object();
            mat.expect_keys(kMaterialKeys);
            Material out;
            out.name = name;
            if (mat.has("diffuse")) out.diffuse = mat.at("diffuse").unit_interval_rgb();
            if (mat.has("specular")) out.specular = mat.at("specular").unit_interval_rgb();
            if (mat.has("emission")) out.emission = mat.at("emission").non_negative_rgb();
            out.two_sided = mat.boolean_or("two_sided", false);
            const bool has_gloss = mat.has("gloss");
            const bool has_frustum = mat.has("frustum");
            if ((has_gloss || has_frustum) && !out.is_specular()) {
                mat.fail("'gloss' and 'frustum' need a non-zero 'specular' reflectance");
            }
            if (has_gloss) out.lobe_exponent = mat.at("gloss").number(1.0, 1e7);
            if (has_frustum) {
                const JsonReader f = mat.at("frustum");
                f.expect_keys({"angle", "resolution"});
                out.frustum_angle = radians(f.at("angle").number(1e-3, 90.0));
                out.frustum_resolution =
                    static_cast<int>(f.integer_or("resolution", kDefaultFrustumResolution, 1, 64));
                if (!has_gloss) {
                    out.lobe_exponent =
                        std::log(kLobeEdgeWeight) / std::log(std::cos(0.5 * out.frustum_angle));
                }
            } else if (has_gloss) {
                set_frustum_from_gloss(out, out.lobe_exponent);
            }
            m_material_index[name] = static_cast<int>(m_scene.materials.size());
            m_scene.materials.push_back(out);
        }
    }

    int material_named(const JsonReader& where) {
        const std::string name = where.string();
        auto it = m_material_index.find(name);
        if (it != m_material_index.end()) return it->second;
        std::vector<std::string> names;
        for (const auto& [k, v] : m_material_index)
            names.push_back(k);
        const std::string hint = closest_match(name, names);
        where.fail("unknown material '" + name + "'" +
                   (hint.empty() ? std::string(" (the scene defines no such material)")
                                 : " (did you mean '" + hint + "'?)"));
    }

    int begin_object(const JsonReader& o, ShapeKind shape, const Mat4& to_world) {
        Object obj;
        obj.name = o.has("name") ? o.at("name").string() : o.path();
        obj.shape = shape;
        obj.object_to_world = to_world;
        obj.world_to_object = glm::inverse(to_world);
        obj.normal_to_world = glm::transpose(glm::inverse(Mat3(to_world)));
        obj.first_polygon = static_cast<int>(m_scene.polygons.size());
        m_scene.objects.push_back(obj);
        return static_cast<int>(m_scene.objects.size()) - 1;
    }
    void end_object(int object) {
        Object& obj = m_scene.objects[object];
        obj.polygon_count = static_cast<int>(m_scene.polygons.size()) - obj.first_polygon;
    }

    // Transforms, validates and adds one polygon. `where` names it in messages.
    void add_checked_polygon(int object, int material, SurfacePart part, std::vector<Vec3> vertices,
                             const Mat4& to_world,
                             const std::function<void(const std::string&)>& fail) {
        for (Vec3& v : vertices)
            v = Vec3(to_world * Vec4(v, 1.0));
        // A mirroring transform would turn fronts inward: keep them outward.
        if (glm::determinant(Mat3(to_world)) < 0.0) std::reverse(vertices.begin(), vertices.end());
        if (auto problem = validate_polygon(vertices)) fail(*problem);
        add_polygon(m_scene, object, material, part, vertices);
    }

    std::vector<Vec3> read_points(const JsonReader& list, size_t min_count) {
        const size_t n = list.size();
        if (n < min_count) {
            list.fail("expected at least " + std::to_string(min_count) + " vertices, got " +
                      std::to_string(n));
        }
        std::vector<Vec3> points(n);
        for (size_t i = 0; i < n; ++i)
            points[i] = list[i].vec3();
        return points;
    }

    void read_object(const JsonReader& o) {
        o.expect_object();
        const std::string type = o.at("type").choice(kObjectTypes);
        if (type == "polygon") {
            o.expect_keys({"type", "name", "material", "transform", "vertices"});
        } else if (type == "polyhedron") {
            o.expect_keys({"type", "name", "material", "transform", "vertices", "faces"});
        } else if (type == "box") {
            o.expect_keys({"type", "name", "material", "transform", "min", "max"});
        } else if (type == "sphere") {
            o.expect_keys(
                {"type", "name", "material", "transform", "center", "radius", "tessellation"});
        } else if (type == "cylinder") {
            o.expect_keys({"type", "name", "material", "transform", "base", "top", "radius",
                           "tessellation", "caps"});
        } else {
            o.expect_keys({"type", "name", "material", "transform", "file"});
        }
        if (o.has("name")) o.at("name").string();
        const Mat4 transform = parse_transform(o);
        if (type == "mesh") {
            read_mesh(o, transform);
            return;
        }
        const int material = material_named(o.at("material"));
        if (type == "polygon") {
            const JsonReader verts = o.at("vertices");
            const int obj = begin_object(o, ShapeKind::flat, transform);
            add_checked_polygon(obj, material, SurfacePart::plane, read_points(verts, 3), transform,
                                [&](const std::string& what) { verts.fail(what); });
            end_object(obj);
        } else if (type == "polyhedron") {
            read_polyhedron(o, material, transform);
        } else if (type == "box") {
            read_box(o, material, transform);
        } else if (type == "sphere") {
            read_sphere(o, material, transform);
        } else {
            read_cylinder(o, material, transform);
        }
    }

    void read_polyhedron(const JsonReader& o, int material, const Mat4& transform) {
        const JsonReader verts = o.at("vertices");
        const std::vector<Vec3> points = read_points(verts, 4);
        const JsonReader faces = o.at("faces");
        if (faces.size() == 0) faces.fail("a polyhedron needs faces");
        const int obj = begin_object(o, ShapeKind::flat, transform);
        for (size_t f = 0; f < faces.size(); ++f) {
            const JsonReader face = faces[f];
            const size_t n = face.size();
            if (n < 3)
                face.fail("a face needs at least 3 vertices, this one has " + std::to_string(n));
            std::vector<Vec3> polygon(n);
            for (size_t k = 0; k < n; ++k) {
                const int64_t index = face[k].integer(0, static_cast<int64_t>(points.size()) - 1);
                polygon[k] = points[static_cast<size_t>(index)];
            }
            add_checked_polygon(obj, material, SurfacePart::plane, polygon, transform,
                                [&](const std::string& what) { face.fail(what); });
        }
        end_object(obj);
    }

    void read_box(const JsonReader& o, int material, const Mat4& transform) {
        const Vec3 lo = o.at("min").vec3(), hi = o.at("max").vec3();
        if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z)) {
            o.at("max").fail("each coordinate of 'max' must exceed that of 'min'");
        }
        const int obj = begin_object(o, ShapeKind::flat, transform);
        auto corner = [&](int i) {
            return Vec3((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
        };
        // Faces wound counter-clockwise seen from outside.
        const int faces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
        for (const auto& f : faces) {
            add_checked_polygon(obj, material, SurfacePart::plane,
                                {corner(f[0]), corner(f[1]), corner(f[2]), corner(f[3])}, transform,
                                [&](const std::string& what) { o.fail(what); });
        }
        end_object(obj);
    }

    void read_sphere(const JsonReader& o, int material, const Mat4& transform) {
        const Vec3 centre = o.at("center").vec3();
        const double radius = o.at("radius").number(kMinRadius, kMaxRadius);
        const int segments = static_cast<int>(o.integer_or(
            "tessellation", kDefaultTessellation, kMinSphereTessellation, kMaxTessellation));
        const int rings = std::max(2, segments / 2);
        Mat4 place(radius);
        place[3] = Vec4(centre, 1.0);
        const Mat4 to_world = transform * place;
        const int obj = begin_object(o, ShapeKind::sphere, to_world);
        auto point = [&](int ring, int seg) {
            const double theta = kPi * ring / rings;
            const double phi = 2.0 * kPi * (seg % segments) / segments;
            return Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                        std::cos(theta));
        };
        auto fail = [&](const std::string& what) { o.fail("tessellation: " + what); };
        for (int r = 0; r < rings; ++r) {
            for (int s = 0; s < segments; ++s) {
                // Outward: counter-clockwise seen from outside.
                std::vector<Vec3> quad;
                if (r == 0) {
                    quad = {point(0, 0), point(1, s), point(1, s + 1)};
                } else if (r == rings - 1) {
                    quad = {point(r, s), point(rings, 0), point(r, s + 1)};
                } else {
                    quad = {point(r, s), point(r + 1, s), point(r + 1, s + 1), point(r, s + 1)};
                }
                add_checked_polygon(obj, material, SurfacePart::curved, quad, to_world, fail);
            }
        }
        end_object(obj);
    }

    void read_cylinder(const JsonReader& o, int material, const Mat4& transform) {
        const Vec3 base = o.at("base").vec3(), top = o.at("top").vec3();
        const double radius = o.at("radius").number(kMinRadius, kMaxRadius);
        const int segments = static_cast<int>(o.integer_or(
            "tessellation", kDefaultTessellation, kMinCylinderTessellation, kMaxTessellation));
        const bool caps = o.boolean_or("caps", true);
        const Vec3 axis = top - base;
        if (!(glm::length(axis) > 0.0)) o.at("top").fail("'top' is the same point as 'base'");
        const Frame f = make_frame(glm::normalize(axis));
        Mat4 place(1.0);
        place[0] = Vec4(radius * f.t, 0.0);
        place[1] = Vec4(radius * f.b, 0.0);
        place[2] = Vec4(axis, 0.0);
        place[3] = Vec4(base, 1.0);
        const Mat4 to_world = transform * place;
        const int obj = begin_object(o, ShapeKind::cylinder, to_world);
        auto point = [&](int s, double z) {
            const double phi = 2.0 * kPi * (s % segments) / segments;
            return Vec3(std::cos(phi), std::sin(phi), z);
        };
        auto fail = [&](const std::string& what) { o.fail("tessellation: " + what); };
        for (int s = 0; s < segments; ++s) {
            add_checked_polygon(obj, material, SurfacePart::curved,
                                {point(s, 0), point(s + 1, 0), point(s + 1, 1), point(s, 1)},
                                to_world, fail);
        }
        if (caps) {
            std::vector<Vec3> bottom, lid;
            for (int s = 0; s < segments; ++s) {
                bottom.push_back(point(segments - s, 0));
                lid.push_back(point(s, 1));
            }
            add_checked_polygon(obj, material, SurfacePart::bottom_cap, bottom, to_world, fail);
            add_checked_polygon(obj, material, SurfacePart::top_cap, lid, to_world, fail);
        }
        end_object(obj);
    }

    enum class MeshFaceResult { polygon, triangulated, degenerate };
    void read_mesh(const JsonReader& o, const Mat4& transform);
    MeshFaceResult add_mesh_face(int object, int material, std::vector<Vec3>& polygon);

    std::string m_file;
    std::filesystem::path m_base;
    Scene m_scene;
    std::map<std::string, int> m_material_index;
};

void Loader::read_mesh(const JsonReader& o, const Mat4& transform) {
    const JsonReader file_key = o.at("file");
    const std::filesystem::path path = m_base / file_key.string();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec) &&
        std::filesystem::symlink_status(path, ec).type() == std::filesystem::file_type::not_found) {
        file_key.fail("the mesh file '" + path.string() + "' does not exist");
    }
    try {
        mesh_format_for(path);
    } catch (const InputError& e) {
        file_key.fail(e.what_wrong());
    }
    const int override_material = o.has("material") ? material_named(o.at("material")) : -1;
    const MeshData mesh = hcrt::read_mesh(path, override_material < 0);
    const std::string file = path.string();
    for (const std::string& w : mesh.warnings)
        m_scene.warnings.push_back(file + ": " + w);

    // Mesh materials: diffuse, specular with the Phong exponent as the lobe exponent, emission.
    std::vector<int> to_scene(mesh.materials.size(), -1);
    if (override_material < 0) {
        for (size_t i = 0; i < mesh.materials.size(); ++i) {
            const MeshMaterial& mt = mesh.materials[i];
            Material m;
            m.name = path.filename().string() + ":" + mt.name;
            m.diffuse = glm::clamp(mt.diffuse, 0.0, 1.0);
            m.specular = glm::clamp(mt.specular, 0.0, 1.0);
            m.emission = glm::max(mt.emission, 0.0);
            if (!is_finite(m.diffuse) || !is_finite(m.specular) || !is_finite(m.emission)) {
                throw InputError(file, "material '" + mt.name + "'", "a colour is not finite");
            }
            if (m.is_specular() && mt.shininess > 1.0 && mt.shininess < 1e4) {
                set_frustum_from_gloss(m, mt.shininess);
            }
            to_scene[i] = static_cast<int>(m_scene.materials.size());
            m_scene.materials.push_back(m);
        }
    }

    const int obj = begin_object(o, ShapeKind::flat, transform);
    const bool mirrored = glm::determinant(Mat3(transform)) < 0.0;
    size_t degenerate = 0;
    std::vector<Vec3> polygon;
    for (const MeshFace& face : mesh.faces) {
        int material = override_material;
        if (material < 0) {
            if (face.material < 0 || static_cast<size_t>(face.material) >= to_scene.size()) {
                throw InputError(
                    file, mesh.describe(face),
                    "the face has no material; give the mesh object a 'material' (" + o.path() +
                        ")" +
                        (mesh_format_for(path) == MeshFormat::obj ? " or the OBJ file a 'usemtl'"
                                                                  : ""));
            }
            material = to_scene[face.material];
        }
        polygon.clear();
        for (uint32_t k = 0; k < face.count; ++k)
            polygon.push_back(
                Vec3(transform * Vec4(mesh.positions[mesh.indices[face.first + k]], 1.0)));
        if (mirrored) std::reverse(polygon.begin(), polygon.end());
        switch (add_mesh_face(obj, material, polygon)) {
            case MeshFaceResult::degenerate:
                ++degenerate;
                break;
            case MeshFaceResult::polygon:
            case MeshFaceResult::triangulated:
                break;
        }
    }
    end_object(obj);
    if (m_scene.objects[obj].polygon_count == 0) {
        throw InputError(file, "",
                         "every face of the mesh is degenerate (" + std::to_string(degenerate) +
                             " faces of zero area)");
    }
    if (degenerate > 0) {
        m_scene.warnings.push_back(file + ": " + std::to_string(degenerate) + " degenerate face" +
                                   (degenerate == 1 ? "" : "s") + " skipped");
    }
}

// Adds one mesh face (world space, wound as in the file). A face that is a valid polygon stays
// one polygon, so the item buffer names the face; one that is not planar (or not simple) is
// triangulated in its best-fit plane and each triangle becomes a polygon of its own, since a
// polygon's plane gives its exact hit points. Faces of zero area are left out.
Loader::MeshFaceResult Loader::add_mesh_face(int object, int material, std::vector<Vec3>& polygon) {
    // Repeated vertices (within validate_polygon's tolerance) are dropped first.
    const double diameter = fit_plane(polygon).diameter;
    std::vector<Vec3> ring;
    for (const Vec3& v : polygon) {
        if (ring.empty() || glm::length(v - ring.back()) > 1e-12 * diameter) ring.push_back(v);
    }
    while (ring.size() > 1 && glm::length(ring.front() - ring.back()) <= 1e-12 * diameter)
        ring.pop_back();
    if (ring.size() < 3) return MeshFaceResult::degenerate;
    if (ring.size() > kMaxMeshFaceVertices) {
        // Validation and ear clipping grow with the square of a face's size.
        throw InputError(m_scene.file, "",
                         "a mesh face has " + std::to_string(ring.size()) + " vertices; at most " +
                             std::to_string(kMaxMeshFaceVertices) + " are read");
    }
    if (!validate_polygon(ring)) {
        add_polygon(m_scene, object, material, SurfacePart::plane, ring);
        return MeshFaceResult::polygon;
    }
    const PlaneFit fit = fit_plane(ring);
    if (!(fit.area > 1e-12 * fit.diameter * fit.diameter)) return MeshFaceResult::degenerate;
    bool any = false;
    for (const auto& t : triangulate_polygon(ring)) {
        const std::vector<Vec3> tri = {ring[t[0]], ring[t[1]], ring[t[2]]};
        if (validate_polygon(tri)) continue;  // a sliver of no area
        add_polygon(m_scene, object, material, SurfacePart::plane, tri);
        any = true;
    }
    return any ? MeshFaceResult::triangulated : MeshFaceResult::degenerate;
}

// Sets `key` (a dotted path) in `root` to `value`, checking the key against the schema.
void apply_override(json& root, const SceneOverride& o) {
    const std::string where = o.origin.empty() ? "--set " + o.key + "=" + o.value : o.origin;
    const size_t dot = o.key.find('.');
    const std::string section = o.key.substr(0, dot);
    if (dot == std::string::npos || (section != "render" && section != "camera")) {
        throw InputError("", where, "only render.KEY and camera.KEY can be set");
    }
    const std::string key = o.key.substr(dot + 1);
    const std::span<const std::string_view> allowed =
        section == "render" ? std::span<const std::string_view>(kRenderKeys)
                            : std::span<const std::string_view>(kCameraKeys);
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        const std::string hint =
            closest_match(key, std::vector<std::string>(allowed.begin(), allowed.end()));
        throw InputError("", where,
                         "unknown key '" + key + "'" +
                             (hint.empty() ? std::string() : " (did you mean '" + hint + "'?)"));
    }
    json value;
    try {
        value = json::parse(o.value);
    } catch (const json::parse_error&) {
        value = o.value;  // a bare word is a string
    } catch (const json::out_of_range&) {
        throw InputError("", where, "the number " + o.value + " is too large for a double");
    }
    if (!root.is_object()) return;  // reported by the loader
    if (!root.contains(section)) root[section] = json::object();
    if (!root[section].is_object()) return;
    root[section][key] = value;
}

Scene load_with_overrides(const std::string& text, const std::string& file_name,
                          const std::filesystem::path& base,
                          std::span<const SceneOverride> overrides) {
    json root = parse_json_text(text, file_name);
    for (const SceneOverride& o : overrides)
        apply_override(root, o);
    try {
        return Loader(file_name, base).load(root);
    } catch (const InputError& e) {
        // A complaint about a value that came from --set names the option, not the file.
        for (const SceneOverride& o : overrides) {
            if (e.file() == file_name && e.where().rfind(o.key, 0) == 0) {
                throw InputError("", o.origin.empty() ? "--set " + o.key + "=" + o.value : o.origin,
                                 e.what_wrong());
            }
        }
        throw;
    }
}

}  // namespace

SceneOverride parse_override(const std::string& text) {
    const size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
        throw InputError("", "--set " + text, "expected KEY=VALUE, e.g. render.hemicube=64");
    }
    return SceneOverride{text.substr(0, eq), text.substr(eq + 1), {}};
}

Scene load_scene(const std::filesystem::path& file, std::span<const SceneOverride> overrides) {
    const std::string text = read_input_file(file, "scene file", kMaxTextFileBytes);
    return load_with_overrides(text, file.string(), file.parent_path(), overrides);
}

Scene load_scene_from_text(const std::string& text, const std::string& file_name,
                           const std::filesystem::path& base_folder,
                           std::span<const SceneOverride> overrides) {
    return load_with_overrides(text, file_name, base_folder, overrides);
}

std::span<const std::string_view> render_keys() {
    return kRenderKeys;
}

}  // namespace hcrt
