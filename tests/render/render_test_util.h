#pragma once
// Helpers for render tests: small scenes written as JSON, and a hemi-cube evaluator.

#include <string>

#include "core/scene/scene_loader.h"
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

// The light-directed sum at p with normal n, with emitter resolution k, through `shafts` if
// given (render/direct/shaft_cache.h), else the whole scene; counted over all calls.
struct WindowProbe {
    explicit WindowProbe(const Scene& s, int k, bool exact_outline = true)
        : scene(s), ctx(make_render_context(s, VspKind::raster)) {
        params = ctx->light_directed;
        params.k = k;
        params.exact_outline = exact_outline;
    }
    // (`own` is the per-thread memory for `shafts`: a ShaftLookup serves one cache.)
    Rgb operator()(const Vec3& p, const Vec3& n, double angle, const ShaftCache* shafts = nullptr,
                   ShaftLookup* own = nullptr) {
        LightDirectedCounts c;
        const Rgb e =
            light_directed_gather(scene, *ctx->vsp, ctx->emitters, params, p, n, angle, state,
                                  scratch, stats, c, shafts, own != nullptr ? own : &lookup);
        counts.windows += c.windows;
        counts.window_pixels += c.window_pixels;
        counts.windows_clear += c.windows_clear;
        counts.windows_outline_clear += c.windows_outline_clear;
        counts.windows_umbra += c.windows_umbra;
        return e;
    }
    const Scene& scene;
    std::unique_ptr<RenderContext> ctx;
    LightDirectedParams params;
    LightDirectedState state;
    RasterScratch scratch;
    RasterStats stats;
    LightDirectedCounts counts;
    ShaftLookup lookup;
};

}  // namespace hcrt::test
