// Light-directed hemi-cubes (render/direct/light_directed.h) against the full hemi-cube, the closed
// form of a rectangle's form factor, and the exact integrator (docs/rendering.md).

#include <doctest/doctest.h>

#include <filesystem>

#include "core/random.h"
#include "core/scene/scene_loader.h"
#include "render/direct/exact_direct_light.h"
#include "render/direct/light_directed.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

const std::filesystem::path kScenes = std::filesystem::path(HCRT_SOURCE_DIR) / "scenes";

// A floor with a 2 x 0.1 light at height 2 and a square occluder at height 1 whose shadow's
// edges cross every window.
std::string thin_light_scene() {
    return scene_json(
        polygon_json("grey", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " +
        polygon_json("lamp", {{-1, 2, -0.05}, {1, 2, -0.05}, {1, 2, 0.05}, {-1, 2, 0.05}}) + ", " +
        polygon_json("grey", {{-0.3, 1, -0.3}, {0.3, 1, -0.3}, {0.3, 1, 0.3}, {-0.3, 1, 0.3}}));
}

}  // namespace

TEST_CASE("a face rectangle's closed-form form factor is the exact delta form factor") {
    for (int n : {8, 32, 128}) {
        const DeltaFormFactors& dff = shared_delta_form_factors(n, FormFactorRule::exact);
        double worst = 0.0;
        for (int f = 0; f < kHemicubeFaces; ++f) {
            const bool top = f == 0;
            for (int j = 0; j < (top ? n : n / 2); ++j) {
                for (int i = 0; i < n; ++i) {
                    const double a0 = -1.0 + 2.0 * i / n, a1 = -1.0 + 2.0 * (i + 1) / n;
                    const double b0 = (top ? -1.0 : 0.0) + 2.0 * j / n, b1 = b0 + 2.0 / n;
                    worst = std::max(worst, std::abs(rectangle_form_factor(top, a0, a1, b0, b1) -
                                                     dff.at(f, i, j)));
                }
            }
        }
        CHECK(worst < 1e-15);
    }
    // The whole hemi-cube: the top face and four sides sum to 1.
    const double top = rectangle_form_factor(true, -1, 1, -1, 1);
    const double side = rectangle_form_factor(false, -1, 1, 0, 1);
    CHECK(std::abs(top + 4 * side - 1.0) < 1e-15);
    // A side face reaching the zenith and the whole horizon: half the hemisphere's cosine.
    CHECK(std::abs(rectangle_form_factor(false, -1e12, 1e12, 0, 1e12) - 0.5) < 1e-11);
}

TEST_CASE("windows on the hemi-cube's own grid give the full hemi-cube's sum to 1e-12") {
    // Occluders cross the windows' edges in all three scenes; orientations are random.
    Scene thin = scene_from_json(thin_light_scene());
    Scene room = load_scene(kScenes / "room.json");
    Scene cornell = load_scene(kScenes / "cornell-box.json");
    for (Scene* s : {&thin, &room, &cornell}) {
        s->render.light_directed = false;  // for the full hemi-cube's probe
        WindowProbe windows(*s, 0, false);
        HemicubeProbe full(*s);
        Rng rng(7);
        const Aabb& box = s->bounds;
        double worst = 0.0, total = 0.0;
        for (int i = 0; i < 200; ++i) {
            Vec3 p, d;
            for (int k = 0; k < 3; ++k)
                p[k] = rng.uniform(box.lo[k], box.hi[k]);
            for (int k = 0; k < 3; ++k)
                d[k] = rng.uniform(-1, 1);
            if (s == &thin) p.y = 0.0, d = Vec3(rng.uniform(-0.3, 0.3), 1, rng.uniform(-0.3, 0.3));
            const Vec3 n = glm::normalize(d);
            const double angle = rng.uniform(0, 2 * kPi);
            const Rgb a = windows(p, n, angle), b = full(p, n, angle);
            worst =
                std::max({worst, std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
            total += b.r + b.g + b.b;
        }
        CHECK(worst < 1e-12);
        CHECK(total > 0.0);  // (the points see light)
        CHECK(windows.counts.windows > 0);
    }
}

TEST_CASE("raising the emitter resolution converges to the exact integrator") {
    const Scene s = scene_from_json(thin_light_scene());
    const ExactDirectLight exact(s);
    for (bool outline : {false, true}) {
        CAPTURE(outline);
        double previous = 1e30;
        for (int k : {4, 16, 64, 256}) {
            WindowProbe windows(s, k, outline);
            windows.params.max_window_pixels = 1 << 30;
            Rng rng(11);
            double error = 0.0, mean = 0.0;
            for (int i = 0; i < 60; ++i) {
                // Points across the penumbra of the occluder and the lit floor beyond.
                const Vec3 p(rng.uniform(-1.5, 1.5), 0.0, rng.uniform(-1.0, 1.0));
                const Vec3 n(0, 1, 0);
                const Rgb a = windows(p, n, rng.uniform(0, 2 * kPi));
                const double e = exact.irradiance(p + windows.params.hemicube.offset * n, n).r;
                error += (a.r - e) * (a.r - e);
                mean += e;
            }
            const double rmse = std::sqrt(error / 60) / (mean / 60);
            MESSAGE("outline ", outline, ", K = ", k, ": RMSE ", rmse);
            CHECK(rmse < previous);
            previous = rmse;
        }
        CHECK(previous < 1e-3);
    }
}

TEST_CASE("emitters behind the point, or facing away, get no window and add nothing") {
    const Scene s = scene_from_json(thin_light_scene());
    WindowProbe windows(s, 16);
    // Above the one-sided light, which faces down; and on the floor facing down.
    CHECK(windows(Vec3(0, 3, 0), Vec3(0, 1, 0), 0.3) == Rgb(0.0));
    CHECK(windows(Vec3(0, 3, 0), Vec3(0, -1, 0), 0.3) == Rgb(0.0));
    CHECK(windows(Vec3(0, 0, 0), Vec3(0, -1, 0), 0.3) == Rgb(0.0));
    CHECK(windows.counts.windows == 0);
    // Under it: one window, on the top face.
    CHECK(windows(Vec3(3, 0, 0), Vec3(0, 1, 0), 0.3).r > 0.0);
    CHECK(windows.counts.windows >= 1);
}

TEST_CASE("a window gives its emitter about K x K pixels, and never more than the cap") {
    const Scene s = scene_from_json(thin_light_scene());
    const Vec3 eye(2.5, 1e-6, 0.0);
    for (int k : {8, 32, 1024}) {
        // Face windows (sampled outline): pixels shaped like the projection's box.
        WindowProbe faces(s, k, false);
        std::vector<EmitterWindow> out;
        find_emitter_windows(s, faces.ctx->emitters, faces.params, eye, Frame{}, 0.0, faces.state,
                             out);
        REQUIRE(!out.empty());
        for (const EmitterWindow& w : out) {
            CHECK(w.face >= 0);
            CHECK(w.pixels() <= std::max(kMaxWindowPixels * 2, 4 * k * k));
            CHECK(w.nx >= 32);
            CHECK(w.ny >= 32);
            CHECK(w.nx <= kMaxWindowResolution);
            CHECK(w.ny <= kMaxWindowResolution);
            if (k <= 32) CHECK(w.pixels() >= k * k);
        }
        // Plane windows (exact outline): square pixels, k x k of them over the 2 x 0.1 light,
        // more over its box (the grid is turned), at most the cap (and two rows and columns
        // for the grid's offset).
        WindowProbe plane(s, k, true);
        out.clear();
        find_emitter_windows(s, plane.ctx->emitters, plane.params, eye, make_frame(Vec3(0, 1, 0)),
                             0.37, plane.state, out);
        REQUIRE(out.size() == 1);
        CHECK(out[0].face == -1);
        CHECK(out[0].pixels() >= std::min(k * k, kMaxWindowPixels));
        CHECK(out[0].pixels() <= kMaxWindowPixels + 2 * (out[0].x1 + out[0].y1) + 4);
        CHECK(out[0].x1 > 4 * out[0].y1);  // the grid follows the light's length
    }
}

TEST_CASE("exact outlines: an unoccluded light is Lambert's value, umbra is exactly dark") {
    // Lights at several distances and tilts with nothing in the way, from floor points: the
    // exact integrator's value (Lambert's formula) to 1e-12, at any turn of the grid.
    const Scene open = scene_from_json(scene_json(
        polygon_json("grey", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " +
        polygon_json("lamp", {{-1, 2, -0.5}, {0.5, 2.4, -0.5}, {0.5, 2.4, 0.5}, {-1, 2, 0.5}}) +
        ", " + polygon_json("lamp2", {{2, 0.5, 1}, {2, 1.5, 1}, {2, 1.5, 2}, {2, 0.5, 2}})));
    const ExactDirectLight exact(open);
    WindowProbe probe(open, 16);
    Rng rng(3);
    for (int i = 0; i < 50; ++i) {
        const Vec3 p(rng.uniform(-3, 1.5), 0.0, rng.uniform(-3, 3)), n(0, 1, 0);
        const Rgb a = probe(p, n, rng.uniform(0, 2 * kPi));
        const Rgb e = exact.irradiance(p + probe.params.hemicube.offset * n, n);
        CHECK(std::abs(a.r - e.r) <= 1e-12 * e.r);
        CHECK(std::abs(a.b - e.b) <= 1e-12 * e.b);
    }
    // Under a large occluder every window pixel over the light is hidden: exactly zero.
    const Scene umbra = scene_from_json(scene_json(
        polygon_json("lamp", {{-0.5, 2, -0.5}, {0.5, 2, -0.5}, {0.5, 2, 0.5}, {-0.5, 2, 0.5}}) +
        ", " + polygon_json("grey", {{-1, 1, -1}, {1, 1, -1}, {1, 1, 1}, {-1, 1, 1}})));
    WindowProbe under(umbra, 16);
    for (int i = 0; i < 20; ++i) {
        const Vec3 p(rng.uniform(-0.01, 0.01), 0.0, rng.uniform(-0.01, 0.01));
        CHECK(under(p, Vec3(0, 1, 0), rng.uniform(0, 2 * kPi)) == Rgb(0.0));
    }
}

TEST_CASE("exact outlines: a light seen edge-on from a wall is not hidden by the wall") {
    // Points on a wall just below a ceiling light's plane, 1.5 to 2.5 away from it: the
    // window's grid on that plane is seen at a grazing angle, and the wall, 1e-6 of the
    // scene's size below the eye and reaching behind it, must stay below it (Lambert's value,
    // as for any unoccluded light), however the grid's view shears its rounding.
    const Scene s = scene_from_json(scene_json(
        polygon_json("grey", {{0, -4, -4}, {0, 2.5, -4}, {0, 2.5, 4}, {0, -4, 4}}) + ", " +
        polygon_json("lamp", {{1.5, 2, -0.5}, {2.5, 2, -0.5}, {2.5, 2, 0.5}, {1.5, 2, 0.5}})));
    const ExactDirectLight exact(s);
    WindowProbe probe(s, 16);
    Rng rng(6);
    for (int i = 0; i < 200; ++i) {
        const Vec3 p(0.0, 2.0 - rng.uniform(0.001, 0.02), rng.uniform(-0.5, 0.5)), n(1, 0, 0);
        const double angle = rng.uniform(0, 2 * kPi);
        const Rgb a = probe(p, n, angle);
        const Rgb e = exact.irradiance(p + probe.params.hemicube.offset * n, n);
        REQUIRE(e.r > 0.0);
        CHECK(std::abs(a.r - e.r) <= 1e-9 * e.r);
        // And the same through the window's shaft.
        CHECK(probe(p, n, angle, probe.ctx->shafts.get()) == a);
    }
}

TEST_CASE("exact outlines: a light set into a ceiling is not hidden by it, seen edge-on") {
    // A light flush with a larger ceiling, both tilted, over a floor far below, seen from points
    // 1e-4 to 0.1 below their plane and 2 to 5 away: the ceiling lies in the light's plane to
    // float rounding, which grows with the scene's size, not with the points' distance.
    const double ca = std::cos(0.3), sa = std::sin(0.3), cb = std::cos(0.2), sb = std::sin(0.2);
    const Mat3 turn = Mat3(Vec3(1, 0, 0), Vec3(0, ca, sa), Vec3(0, -sa, ca)) *
                      Mat3(Vec3(cb, sb, 0), Vec3(-sb, cb, 0), Vec3(0, 0, 1));
    auto at = [&](double x, double y, double z) { return turn * Vec3(x, y, z); };
    const Scene s = scene_from_json(scene_json(
        polygon_json("grey",
                     {at(-20, -20, -20), at(-20, -20, 20), at(20, -20, 20), at(20, -20, -20)}) +
        ", " +
        polygon_json("lamp", {at(3, 2, -0.5), at(4, 2, -0.5), at(4, 2, 0.5), at(3, 2, 0.5)}) +
        ", " + polygon_json("grey", {at(2, 2, -2), at(6, 2, -2), at(6, 2, 2), at(2, 2, 2)})));
    const ExactDirectLight exact(s);
    WindowProbe probe(s, 16);
    Rng rng(7);
    for (int i = 0; i < 400; ++i) {
        const double below = std::exp(rng.uniform(std::log(1e-4), std::log(1e-1)));
        const Vec3 p = at(rng.uniform(-1, 1), 2.0 - below, rng.uniform(-0.5, 0.5));
        const Vec3 n = turn * Vec3(1, 0, 0);
        const Rgb a = probe(p, n, rng.uniform(0, 2 * kPi));
        const Rgb e = exact.irradiance(p + probe.params.hemicube.offset * n, n);
        REQUIRE(e.r > 0.0);
        CHECK(std::abs(a.r - e.r) <= 1e-9 * e.r);
    }
}

TEST_CASE("exact outlines: inside a closed emitting box the sum is the box's intensity") {
    // Every face emits; each window's edge pixels see the neighbouring faces, nearer than the
    // face's plane outside its outline, which must not count as occluders.
    const Scene s = scene_from_json(scene_json(
        R"({"type": "box", "material": "lamp2", "min": [-1, -1, -1], "max": [2, 1.5, 1]})"));
    WindowProbe probe(s, 16);
    Rng rng(4);
    for (int i = 0; i < 40; ++i) {
        Vec3 p, d;
        for (int k = 0; k < 3; ++k)
            p[k] = rng.uniform(-0.9, 0.9);
        for (int k = 0; k < 3; ++k)
            d[k] = rng.uniform(-1, 1);
        const Rgb e = probe(p, glm::normalize(d), rng.uniform(0, 2 * kPi));
        CHECK(std::abs(e.r - 2.0) < 1e-9 * 2);
        CHECK(std::abs(e.b - 4.0) < 1e-9 * 4);
    }
}

TEST_CASE(
    "integrator = auto: the exact term where few triangles can hide a light, windows elsewhere") {
    // One light over a floor: with one occluder the exact term is cheap and auto is exact; under
    // a grid of 40 small occluders (80 triangles in the light's pyramid) it is the window's.
    std::string objects =
        polygon_json("grey", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " +
        polygon_json("lamp", {{-0.5, 2, -0.5}, {0.5, 2, -0.5}, {0.5, 2, 0.5}, {-0.5, 2, 0.5}});
    const std::string one =
        objects + ", " +
        polygon_json("grey", {{-0.2, 1, -0.2}, {0.2, 1, -0.2}, {0.2, 1, 0.2}, {-0.2, 1, 0.2}});
    std::string many = objects;
    for (int i = 0; i < 8; ++i) {
        for (int j = 0; j < 5; ++j) {
            const double x = -0.4 + 0.1 * i, z = -0.25 + 0.1 * j, y = 1.0 + 0.01 * (i + j);
            many += ", " +
                    polygon_json(
                        "grey",
                        {{x, y, z}, {x + 0.04, y, z}, {x + 0.04, y, z + 0.04}, {x, y, z + 0.04}});
        }
    }
    for (const bool crowded : {false, true}) {
        CAPTURE(crowded);
        const Scene s =
            scene_from_json(scene_json(crowded ? many : one, R"({"integrator": "auto"})"));
        Scene exact_scene = s;
        exact_scene.render.integrator = IntegratorKind::exact;
        Scene window_scene = s;
        window_scene.render.integrator = IntegratorKind::hemicube;
        HemicubeProbe automatic(s), exact(exact_scene), windows(window_scene);
        Rng rng(8);
        for (int i = 0; i < 20; ++i) {
            const Vec3 p(rng.uniform(-0.3, 0.3), 0.0, rng.uniform(-0.3, 0.3)), n(0, 1, 0);
            const double angle = rng.uniform(0, 2 * kPi);
            const Rgb a = automatic(p, n, angle);
            CHECK(a == (crowded ? windows(p, n, angle) : exact(p, n, angle)));
        }
        CHECK((automatic.ts.stats.exact_evaluations > 0) == !crowded);
        CHECK((automatic.ts.stats.hemicubes > 0) == crowded);
    }
}
