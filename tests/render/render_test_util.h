#pragma once
// Helpers for render tests: small scenes written as JSON, and a hemi-cube evaluator.

#include <string>

#include "core/scene_loader.h"
#include "render/shading.h"

namespace hcrt::test {

inline Scene scene_from_json(const std::string& text) {
    return load_scene_from_text(text, "test.json", ".");
}

// A JSON polygon object.
inline std::string polygon_json(const std::string& material, std::initializer_list<Vec3> v) {
    std::string s = R"({"type": "polygon", "material": ")" + material + R"(", "vertices": [)";
    bool first = true;
    for (const Vec3& p : v) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s[%.17g, %.17g, %.17g]", first ? "" : ", ", p.x, p.y, p.z);
        s += buf;
        first = false;
    }
    return s + "]}";
}

inline std::string scene_json(const std::string& objects, const std::string& render = "{}") {
    return R"({"camera": {"eye": [0, 0.5, -6], "look_at": [0, 0.5, 0], "fov": 40, "resolution": [32, 32]},
      "render": )" +
           render + R"(,
      "materials": {"grey": {"diffuse": [0.5, 0.5, 0.5]}, "black": {"diffuse": [0, 0, 0]},
                    "lamp": {"emission": [1, 1, 1]}, "lamp2": {"emission": [2, 3, 4], "two_sided": true},
                    "mirror": {"specular": [0.8, 0.8, 0.8]},
                    "glossy": {"specular": [0.5, 0.5, 0.5], "frustum": {"angle": 12, "resolution": 4}}},
      "objects": [)" +
           objects + "]}";
}

// The hemi-cube sum (eq. 4 without rho) at p with normal n.
struct HemicubeProbe {
    explicit HemicubeProbe(const Scene& s)
        : scene(s), ctx(make_render_context(s, VspKind::raster)) {}
    Rgb operator()(const Vec3& p, const Vec3& n, double angle = 0.0) {
        return gather_direct_light(*ctx, ts, p, n, angle);
    }
    const Scene& scene;
    std::unique_ptr<RenderContext> ctx;
    ThreadState ts;
};

}  // namespace hcrt::test
