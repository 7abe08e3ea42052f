// Shafts (render/direct/shaft_cache.h): every triangle a ray from a cube to its emitter can meet is
// in the cube's shaft, and light-directed windows through shafts give the whole scene's sums.

#include <doctest/doctest.h>

#include <filesystem>

#include "core/random.h"
#include "core/scene/scene_loader.h"
#include "render/direct/light_directed.h"
#include "render/direct/shaft_cache.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

const std::filesystem::path kScenes = std::filesystem::path(HCRT_SOURCE_DIR) / "scenes";

// Whether segment [a, b] meets triangle (p, q, r) (double precision; edges count).
bool segment_meets(const Vec3& a, const Vec3& b, const Vec3& p, const Vec3& q, const Vec3& r) {
    const Vec3 d = b - a, e1 = q - p, e2 = r - p;
    const Vec3 h = glm::cross(d, e2);
    const double det = glm::dot(e1, h);
    if (std::abs(det) < 1e-14) return false;
    const Vec3 s = a - p;
    const double u = glm::dot(s, h) / det;
    const Vec3 k = glm::cross(s, e1);
    const double v = glm::dot(d, k) / det, t = glm::dot(e2, k) / det;
    return u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0 && t <= 1.0;
}

// The objects of a floor and a tilted light 3 above it, for occluders to be added between.
std::string floor_and_tilted_lamp() {
    return polygon_json("grey", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " +
           polygon_json("lamp", {{-1, 3, -0.5}, {1, 3.4, -0.5}, {1, 3.4, 0.5}, {-1, 3, 0.5}});
}

}  // namespace

TEST_CASE("a shaft holds every triangle that a segment from its cube to its emitter meets") {
    // A floor, a tilted light and 200 random small triangles between them.
    Rng rng(5);
    std::string objects = floor_and_tilted_lamp();
    for (int i = 0; i < 200; ++i) {
        const Vec3 c(rng.uniform(-3, 3), rng.uniform(0.3, 2.7), rng.uniform(-3, 3));
        auto corner = [&] {
            return c + Vec3(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
        };
        objects += ", " + polygon_json("grey", {corner(), corner(), corner()});
    }
    const Scene scene = scene_from_json(scene_json(objects));
    const auto ctx = make_render_context(scene, VspKind::raster);
    REQUIRE(ctx->shafts != nullptr);
    const ShaftCache& cache = *ctx->shafts;
    const Vec3 centre = ctx->raster.centre;
    ShaftLookup scratch;
    size_t met = 0, held = 0;
    for (int i = 0; i < 40; ++i) {
        const Vec3 lo(rng.uniform(-3.5, 3.0), rng.uniform(0.0, 2.0), rng.uniform(-3.5, 3.0));
        const Shaft shaft = cache.build(0, lo, scratch);
        REQUIRE_FALSE(shaft.whole_scene);
        held += shaft.corners.size() / 3;
        // Within the per-triangle bound that the memory estimate counts for unkept shafts.
        CHECK(shaft.bytes() <=
              (shaft.corners.size() / 3 + 32) * (kMaxShaftBytes / kMaxShaftTriangles));
        auto in_shaft = [&](const Vec3& p, const Vec3& q, const Vec3& r) {
            for (size_t k = 0; k < shaft.corners.size(); k += 3) {
                if (glm::length(shaft.corners[k] + centre - p) < 1e-6 &&
                    glm::length(shaft.corners[k + 1] + centre - q) < 1e-6 &&
                    glm::length(shaft.corners[k + 2] + centre - r) < 1e-6)
                    return true;
            }
            return false;
        };
        for (int j = 0; j < 300; ++j) {
            const Vec3 a =
                lo + cache.cube_size() * Vec3(rng.uniform(), rng.uniform(), rng.uniform());
            // A point of the lamp (a parallelogram), short of its plane by a little more than
            // the far cull's reach.
            const double u = rng.uniform(), v = rng.uniform();
            const Vec3 b = scene.polygon_vertex(static_cast<int>(ctx->emitters.polygon_of[0]), 0) +
                           u * Vec3(2, 0.4, 0) + v * Vec3(0, 0, 1);
            const Vec3 end = b + 1e-3 * glm::normalize(a - b);
            for (size_t t = 0; t < scene.triangles.size(); ++t) {
                if (scene.triangles[t].polygon == ctx->emitters.polygon_of[0]) continue;
                const auto& v3 = scene.triangles[t].v;
                const Vec3 &p = scene.positions[v3[0]], &q = scene.positions[v3[1]],
                           &r = scene.positions[v3[2]];
                if (!segment_meets(a, end, p, q, r)) continue;
                ++met;
                REQUIRE(in_shaft(Vec3(Vec3f(p - centre)) + centre, Vec3(Vec3f(q - centre)) + centre,
                                 Vec3(Vec3f(r - centre)) + centre));
            }
        }
    }
    CHECK(met > 500);
    // And the shafts leave most of the scene out.
    CHECK(held < 40 * scene.triangles.size() / 4);
}

TEST_CASE("windows through shafts give the whole scene's sums, bit for bit") {
    const Scene scene = load_scene((kScenes / "room.json").string());
    WindowProbe probe(scene, scene.render.emitter_resolution);
    REQUIRE(probe.ctx->shafts != nullptr);
    // The same again with a cache that keeps nothing (each shaft built again once it has left
    // the last few its lookup keeps).
    ShaftCache unkept(scene, probe.ctx->raster, probe.ctx->emitters, probe.ctx->light_directed, 0);
    ShaftLookup unkept_lookup;
    Rng rng(11);
    size_t points = 0;
    for (int i = 0; i < 1500; ++i) {
        // The floor, the rug and the table top face up: the tangent plane never cuts the lights.
        const int surface = i % 3;
        const Vec3 p = surface == 0   ? Vec3(rng.uniform(-2.9, 2.9), 0.0, rng.uniform(-3.9, 2.9))
                       : surface == 1 ? Vec3(rng.uniform(-1.7, 1.5), 0.005, rng.uniform(0.95, 1.85))
                                      : Vec3(rng.uniform(-0.8, 0.8), 0.76, rng.uniform(0.1, 1.1));
        const Vec3 n(0, 1, 0);
        const double angle = rng.uniform(0.0, 2.0 * kPi);
        const Rgb whole = probe(p, n, angle, nullptr);
        const Rgb shafted = probe(p, n, angle, probe.ctx->shafts.get());
        const Rgb rebuilt = probe(p, n, angle, &unkept, &unkept_lookup);
        REQUIRE(shafted == whole);
        REQUIRE(rebuilt == whole);
        ++points;
    }
    // Most windows' shafts were clear, some rasterized their own triangles, and nothing was
    // kept past the zero budget.
    CHECK(probe.counts.windows_clear > probe.counts.windows / 6);
    // Others were settled by their outlines: clear, or in the table's umbra.
    CHECK(probe.counts.windows_outline_clear > probe.counts.windows / 50);
    CHECK(probe.counts.windows_umbra > probe.counts.windows / 50);
    CHECK(probe.counts.window_pixels > 0);
    CHECK(probe.ctx->shafts->entries() > 10);
    CHECK(unkept.entries() == 0);
}

TEST_CASE("outline tests settle windows as their sums would, bit for bit, by occluders near them") {
    // A floor, a tilted light, and between them quads of random size, tilt and height (flat
    // and convex: each can hide the light alone), some turned into non-convex arrowheads, and
    // slivers that pass close by the eyes.
    Rng rng(23);
    std::string objects = floor_and_tilted_lamp();
    for (int i = 0; i < 12; ++i) {
        const Vec3 c(rng.uniform(-2, 2), rng.uniform(0.2, 1.2), rng.uniform(-2, 2));
        const double a = rng.uniform(0.1, 0.5), b = rng.uniform(0.1, 0.5);
        const double tilt = rng.uniform(-0.3, 0.3);
        const Vec3 u(a, tilt * a, 0), v(0, -tilt * b, b);
        if (i % 4 == 3) {
            objects += ", " + polygon_json("grey", {c - u - v, c + u - v, c - 0.5 * u, c + u + v,
                                                    c - u + v});
        } else {
            objects += ", " + polygon_json("grey", {c - u - v, c + u - v, c + u + v, c - u + v});
        }
    }
    for (int i = 0; i < 6; ++i) {
        const Vec3 c(rng.uniform(-2, 2), rng.uniform(0.0, 0.1), rng.uniform(-2, 2));
        objects +=
            ", " + polygon_json("grey", {c, c + Vec3(0.3, 1.5, 0.01), c + Vec3(0.31, 1.5, 0)});
    }
    const Scene scene = scene_from_json(scene_json(objects));
    WindowProbe probe(scene, 16);
    REQUIRE(probe.ctx->shafts != nullptr);
    for (int i = 0; i < 6000; ++i) {
        const Vec3 p(rng.uniform(-2.5, 2.5), 0.0, rng.uniform(-2.5, 2.5));
        const Vec3 n(0, 1, 0);
        const double angle = rng.uniform(0.0, 2.0 * kPi);
        const Rgb whole = probe(p, n, angle, nullptr);
        REQUIRE(probe(p, n, angle, probe.ctx->shafts.get()) == whole);
    }
    CHECK(probe.counts.windows_outline_clear > 100);
    CHECK(probe.counts.windows_umbra > 100);
    CHECK(probe.counts.window_pixels > 0);
}

TEST_CASE("past the budget a thread keeps its last shafts, and builds each once while it does") {
    const Scene scene = load_scene((kScenes / "room.json").string());
    const auto ctx = make_render_context(scene, VspKind::raster);
    REQUIRE(ctx->emitters.count() >= 2);
    ShaftCache cache(scene, ctx->raster, ctx->emitters, ctx->light_directed, 0);
    ShaftLookup lookup;
    // Eyes in five cubes along the floor, three cubes apart.
    auto eye = [&](int cube) { return Vec3(-2.0 + cube * 3.0 * cache.cube_size(), 0.0, 0.5); };
    // Four cubes for both lights, met five times: eight shafts, as many as a lookup keeps.
    // Its recent slots are cleared each time, as if other cubes had taken them.
    for (int round = 0; round < 5; ++round) {
        lookup.recent.fill(ShaftLookup::Slot{});
        for (int cube = 0; cube < 4; ++cube) {
            for (uint32_t e = 0; e < 2; ++e)
                CHECK_FALSE(cache.find(e, eye(cube), lookup).whole_scene);
        }
    }
    CHECK(cache.entries() == 0);
    CHECK(lookup.builds == 8);
    // A ninth replaces the oldest (the first cube's, first light's), which is then built
    // again when met; the last cube's stay.
    cache.find(0, eye(4), lookup);
    CHECK(lookup.builds == 9);
    lookup.recent.fill(ShaftLookup::Slot{});
    cache.find(0, eye(0), lookup);
    CHECK(lookup.builds == 10);
    cache.find(1, eye(3), lookup);
    CHECK(lookup.builds == 10);
}

TEST_CASE("a shaft keeps a closed solid's faces toward its cube, an open one's all") {
    // A light above a closed box and a lidless one, side by side.
    const std::string lamp = polygon_json("lamp", {{-2, 4, -1}, {2, 4, -1}, {2, 4, 1}, {-2, 4, 1}});
    const std::string closed =
        R"({"type": "box", "material": "grey", "min": [-1.5, 1, -0.5], "max": [-0.5, 2, 0.5]})";
    std::string open;
    const double x0 = 0.5, x1 = 1.5;
    open += polygon_json("grey", {{x0, 1, -0.5}, {x1, 1, -0.5}, {x1, 1, 0.5}, {x0, 1, 0.5}});
    open += ", " + polygon_json("grey", {{x0, 1, -0.5}, {x0, 1, 0.5}, {x0, 2, 0.5}, {x0, 2, -0.5}});
    open += ", " + polygon_json("grey", {{x1, 1, -0.5}, {x1, 2, -0.5}, {x1, 2, 0.5}, {x1, 1, 0.5}});
    open +=
        ", " + polygon_json("grey", {{x0, 1, -0.5}, {x0, 2, -0.5}, {x1, 2, -0.5}, {x1, 1, -0.5}});
    open += ", " + polygon_json("grey", {{x0, 1, 0.5}, {x1, 1, 0.5}, {x1, 2, 0.5}, {x0, 2, 0.5}});
    const Scene scene = scene_from_json(scene_json(lamp + ", " + closed + ", " + open));
    const auto ctx = make_render_context(scene, VspKind::raster);
    const ShaftCache& cache = *ctx->shafts;
    ShaftLookup scratch;
    const Vec3 centre = ctx->raster.centre;
    // Triangles of the shaft whose vertices all lie at x < 0 (the closed box) or x > 0.
    auto count = [&](const Shaft& s, bool left) {
        size_t k = 0;
        for (size_t i = 0; i < s.corners.size(); i += 3) {
            const double x = s.corners[i].x + centre.x;
            k += left ? x < 0.0 : x > 0.0;
        }
        return k;
    };
    // Below both boxes, between them: of the closed box only its bottom (two triangles) and
    // the side that faces the cube (two); of the open box every face that meets the shaft.
    const double h = cache.cube_size();
    const Shaft below = cache.build(0, Vec3(-0.5 * h, 0.0, -0.5 * h), scratch);
    CHECK(count(below, true) == 4);
    CHECK(count(below, false) == 8);
    // Inside the closed box's bounds its faces stay, the top (which the cube lies behind) too.
    const Shaft inside = cache.build(0, Vec3(-1.0, 1.5, 0.0), scratch);
    size_t top = 0;
    for (size_t i = 0; i < inside.corners.size(); i += 3) {
        bool on_top = inside.corners[i].x + centre.x < 0.0;
        for (int j = 0; j < 3; ++j)
            on_top = on_top && std::abs(inside.corners[i + j].y + centre.y - 2.0) < 1e-6;
        top += on_top;
    }
    CHECK(top == 2);
}

TEST_CASE("outline tests agree with the sums at eyes on occluders, and near a light's plane") {
    // Random scenes: a tilted light of random size and height over a floor, and 25 quads,
    // triangles and arrowheads of sizes 0.01 to 2 at all tilts. Eyes on the floor, on the quads
    // (as often as not within e^-12 to e^-1 of their edges), and in the air with any normal, up
    // to 1e-4 below the light's plane.
    size_t settled = 0;
    for (int trial = 0; trial < 20; ++trial) {
        CAPTURE(trial);
        Rng rng(1000 + trial);
        const double tilt = rng.uniform(-0.6, 0.6), h = rng.uniform(1.0, 4.0);
        const double size = rng.uniform(0.05, 1.5);
        std::string objects =
            polygon_json("grey", {{-6, 0, -6}, {-6, 0, 6}, {6, 0, 6}, {6, 0, -6}}) + ", " +
            polygon_json("lamp", {{-size, h, -0.5 * size},
                                  {size, h + tilt * size, -0.5 * size},
                                  {size, h + tilt * size, 0.5 * size},
                                  {-size, h, 0.5 * size}});
        std::vector<std::array<Vec3, 3>> quads;  // centre and half sides
        for (int i = 0; i < 25; ++i) {
            const Vec3 c(rng.uniform(-2, 2), rng.uniform(0.0, h), rng.uniform(-2, 2));
            const double a = std::exp(rng.uniform(std::log(0.01), std::log(2.0)));
            const double b = std::exp(rng.uniform(std::log(0.01), std::log(2.0)));
            const Vec3 u(a, rng.uniform(-1, 1) * a, rng.uniform(-0.3, 0.3) * a);
            const Vec3 v(rng.uniform(-0.3, 0.3) * b, rng.uniform(-1, 1) * b, b);
            if (i % 5 == 4) {
                objects += ", " + polygon_json("grey", {c - u - v, c + u - v, c - 0.5 * u,
                                                        c + u + v, c - u + v});
            } else if (i % 5 == 3) {
                objects += ", " + polygon_json("grey", {c - u - v, c + u - v, c + v});
            } else {
                objects +=
                    ", " + polygon_json("grey", {c - u - v, c + u - v, c + u + v, c - u + v});
                quads.push_back({c, u, v});
            }
        }
        const Scene scene = scene_from_json(scene_json(objects));
        WindowProbe probe(scene, 16);
        REQUIRE(probe.ctx->shafts != nullptr);
        for (int i = 0; i < 1500; ++i) {
            Vec3 p, n;
            if (i % 3 == 0) {
                p = Vec3(rng.uniform(-4, 4), 0.0, rng.uniform(-4, 4));
                n = Vec3(0, 1, 0);
            } else if (i % 3 == 1) {
                const double below = std::exp(rng.uniform(std::log(1e-4), 0.0));
                p = Vec3(rng.uniform(-3, 3), h - below, rng.uniform(-3, 3));
                n = glm::normalize(
                    Vec3(rng.uniform(-1, 1), rng.uniform(-0.2, 1), rng.uniform(-1, 1)));
            } else {
                const auto& q = quads[static_cast<size_t>(rng.uniform(0, quads.size() - 1e-9))];
                double s = rng.uniform(-1, 1);
                if (std::abs(s) > 0.5) s = std::copysign(1.0 - std::exp(rng.uniform(-12, -1)), s);
                n = glm::normalize(glm::cross(q[1], q[2]));
                if (n.y < 0) n = -n;
                p = q[0] + s * q[1] + rng.uniform(-1, 1) * q[2];
            }
            const double angle = rng.uniform(0.0, 2.0 * kPi);
            const Rgb whole = probe(p, n, angle, nullptr);
            REQUIRE(probe(p, n, angle, probe.ctx->shafts.get()) == whole);
        }
        settled += probe.counts.windows_outline_clear + probe.counts.windows_umbra;
    }
    CHECK(settled > 300);
}

namespace {

// A strip of light narrower than a window's pixel at K = 2 (about 0.11 of the scene across)
// over a floor, with `occluder` beside it, the shafts' margins made for those pixels. Over
// 4000 eyes on the floor at x in [x0, x1), z in [-0.3, 0.3), and normals up, REQUIREs that
// every window through the shafts gives the whole scene's sum, bit for bit, and returns at how
// many eyes with x below `counted_below` the occluder changes the sum.
int strip_eyes_changed(const std::string& occluder, uint64_t seed, double x0, double x1,
                       double counted_below) {
    const char* const render = R"({"emitter_resolution": 2})";
    const std::string floor_and_strip =
        polygon_json("grey", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " +
        polygon_json("lamp", {{0.45, 2, -0.5}, {0.5, 2, -0.5}, {0.5, 2, 0.5}, {0.45, 2, 0.5}});
    const Scene scene = scene_from_json(scene_json(floor_and_strip + ", " + occluder, render));
    const Scene open = scene_from_json(scene_json(floor_and_strip, render));
    WindowProbe probe(scene, 2), unoccluded(open, 2);
    REQUIRE(probe.ctx->shafts != nullptr);
    Rng rng(seed);
    int changed = 0;
    for (int i = 0; i < 4000; ++i) {
        const Vec3 p(rng.uniform(x0, x1), 0.0, rng.uniform(-0.3, 0.3));
        const double angle = rng.uniform(0.0, 2.0 * kPi);
        const Rgb whole = probe(p, Vec3(0, 1, 0), angle, nullptr);
        REQUIRE(probe(p, Vec3(0, 1, 0), angle, probe.ctx->shafts.get()) == whole);
        if (p.x < counted_below && !(whole == unoccluded(p, Vec3(0, 1, 0), angle))) ++changed;
    }
    return changed;
}

}  // namespace

TEST_CASE("an occluder just outside a light's outline is rasterized, not settled clear") {
    // A strip of light narrower than a window's pixel at K = 2 (about 0.11 of the scene
    // across), and halfway up a wide quad whose edge, seen from the eyes, lies from 0.03
    // inside to 0.17 outside the strip's long edge. A pixel that straddles the outline with no
    // neighbour whose centre lies inside takes its own centre's word, so an occluder up to
    // sqrt(2) / 2 of a pixel outside the outline can hide it: only one farther than the
    // hull's growth (0.75 of a pixel) may be settled clear. Every window must give the whole
    // scene's sum, bit for bit; and the quad must change some sums (else nothing is tested).
    // The edge at x = 0.26 and height 1 projects from (x, 0) to 0.52 - x on the light.
    const int changed = strip_eyes_changed(
        polygon_json("grey", {{0.26, 1, -3}, {0.26, 1, 3}, {3, 1, 3}, {3, 1, -3}}), 31, -0.15, 0.05,
        0.02);
    // Measured: 414 of the eyes with the edge outside the strip see a changed sum. (None of
    // these windows is settled clear; with the hull grown by 0.1 of a pixel instead, some
    // are, and their sums are wrong.)
    CHECK(changed > 100);
}

TEST_CASE("a shaft holds an occluder beside its light, within the margin of its plane") {
    // The strip of light as above and, just below its plane, a thin strip beside it, from
    // about a third to a half of a window's pixel outside the light's edge as the eyes see
    // it: outside the light's rectangle, but inside the rectangle grown by the shaft's margin
    // (0.75 of a pixel), and able to hide pixels that straddle the outline.
    const int changed = strip_eyes_changed(
        polygon_json(
            "grey", {{0.52, 1.95, -0.6}, {0.52, 1.95, 0.6}, {0.54, 1.95, 0.6}, {0.54, 1.95, -0.6}}),
        37, -0.3, 0.3, 1.0);
    // Measured: 1297 of the 4000 eyes see a changed sum.
    CHECK(changed > 100);
}
