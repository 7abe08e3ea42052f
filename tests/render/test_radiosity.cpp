// Interreflection: the radiosity pre-pass and the final gather (render/indirect/radiosity.h),
// against closed forms: a furnace, two parallel squares, and the same image at any thread count.

#include <doctest/doctest.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "render/direct/exact_direct_light.h"
#include "render/indirect/radiosity.h"
#include "render/integrator.h"
#include "render/memory_estimate.h"
#include "render/render_context.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// A closed box whose every wall emits E (both sides) and reflects rho.
std::string furnace_json(double e, double rho, const std::string& render) {
    char materials[256];
    std::snprintf(
        materials, sizeof materials,
        R"({"wall": {"diffuse": [%.17g, %.17g, %.17g], "emission": [%.17g, %.17g, %.17g], "two_sided": true}})",
        rho, rho, rho, e, e, e);
    return std::string(
               R"({"camera": {"eye": [0.2, 0.5, -0.3], "look_at": [0, 0.4, 0.6], "fov": 60, "resolution": [12, 9]},
      "render": )") +
           render + R"(, "materials": )" + materials +
           R"(, "objects": [{"type": "box", "material": "wall", "min": [-1, 0, -1], "max": [1, 1.5, 1]}]})";
}

// Form factor from a point at distance 1 below the corner of an a x b rectangle parallel to
// its plane (Howell, catalogue B-3).
double corner_form_factor(double a, double b) {
    const double sa = std::sqrt(1 + a * a), sb = std::sqrt(1 + b * b);
    return (a / sa * std::atan(b / sa) + b / sb * std::atan(a / sb)) / (2 * kPi);
}

// Between two directly opposed parallel x by y rectangles at distance 1 (Howell, C-11).
double parallel_form_factor(double x, double y) {
    const double x1 = 1 + x * x, y1 = 1 + y * y;
    return 2 / (kPi * x * y) *
           (0.5 * std::log(x1 * y1 / (x1 + y1 - 1)) +
            x * std::sqrt(y1) * std::atan(x / std::sqrt(y1)) +
            y * std::sqrt(x1) * std::atan(y / std::sqrt(x1)) - x * std::atan(x) - y * std::atan(y));
}

// A grey 4 x 4 floor (polygon 0, facing up) and `objects`, with radiosity over patches of
// 0.5 and the exact direct term.
Scene floor_scene(const std::string& objects) {
    return scene_from_json(scene_json(
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," + objects,
        R"({"indirect": "radiosity", "integrator": "exact", "patch_size": 0.5})"));
}

}  // namespace

TEST_CASE("furnace: every patch of a closed emitting box has B = E / (1 - rho)") {
    const double e = 0.8, rho = 0.6;
    const Scene scene = scene_from_json(furnace_json(
        e, rho, R"({"indirect": "radiosity", "patch_size": 0.5, "radiosity_tolerance": 1e-6})"));
    const auto ctx = make_render_context(scene, VspKind::raster);
    REQUIRE(ctx->radiosity);
    const Radiosity& r = *ctx->radiosity;
    CHECK(r.patch_count() > 100);
    for (size_t i = 0; i < r.patch_count(); ++i) {
        // The box's faces point out: the back side is the inside, the front sees nothing.
        CHECK(r.radiosity(i, 1).g == doctest::Approx(e / (1 - rho)).epsilon(1e-4));
        CHECK(r.radiosity(i, 0).g == doctest::Approx(e).epsilon(1e-9));
        CHECK(r.form_factor_total(i, 1) == doctest::Approx(1.0).epsilon(1e-5));
    }
    // The final gather: every pixel sees E + rho (direct E + reflected E rho / (1 - rho)).
    RenderOptions options;
    const Image image = render_image(scene, options).image;
    for (size_t p = 0; p < size_t(image.width) * image.height; ++p)
        CHECK(image.at(int(p % image.width), int(p / image.width))[1] ==
              doctest::Approx(e / (1 - rho)).epsilon(1e-5));
    CHECK(r.stats().iterations > 5);
    CHECK(r.stats().residual <= 1e-6);
}

TEST_CASE("two parallel squares: the pre-pass's form factors against the closed forms") {
    // Unit squares at distance 1, facing each other; nothing else.
    const std::string objects = polygon_json("grey", {{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}}) +
                                "," +
                                polygon_json("grey", {{0, 1, 0}, {1, 1, 0}, {1, 1, 1}, {0, 1, 1}});
    const Scene scene =
        scene_from_json(scene_json(objects, R"({"indirect": "radiosity", "patch_size": 0.1})"));
    REQUIRE(scene.polygons[0].normal.y > 0.5);  // the lower square faces up, the upper down
    REQUIRE(scene.polygons[1].normal.y < -0.5);
    const auto ctx = make_render_context(scene, VspKind::raster);
    const Radiosity& r = *ctx->radiosity;
    std::vector<uint32_t> upper;  // the upper square's sides that face down (its front)
    double area = 0.0, weighted = 0.0;
    for (size_t i = 0; i < r.patch_count(); ++i)
        if (r.patch_polygon(i) == 1) upper.push_back(static_cast<uint32_t>(2 * i));
    // Each of the lower square's patches sees the upper square from within the lower one:
    // at least what its corner sees, at most what its centre sees.
    const double at_corner = corner_form_factor(1, 1), at_centre = 4 * corner_form_factor(0.5, 0.5);
    for (size_t i = 0; i < r.patch_count(); ++i) {
        if (r.patch_polygon(i) != 0) continue;
        const double f = r.form_factor(i, 0, upper);
        CHECK(f >= at_corner - 2e-3);
        CHECK(f <= at_centre + 2e-3);
        CHECK(r.form_factor_total(i, 0) == doctest::Approx(f).epsilon(1e-6));  // nothing else
        CHECK(r.form_factor_total(i, 1) == 0.0);                               // below: nothing
        area += r.patch_area(i);
        weighted += r.patch_area(i) * f;
    }
    CHECK(area == doctest::Approx(1.0).epsilon(1e-12));
    // Every patch centre is found in its own patch (the lookup the hemi-cubes' pixels use).
    for (size_t i = 0; i < r.patch_count(); ++i)
        CHECK(r.patch_at(r.patch_polygon(i), r.patch_centre(i)) == i);
    MESSAGE("area-to-area form factor ", weighted / area, " against ", parallel_form_factor(1, 1));
    // Summed over the square: the area-to-area form factor, 0.19982.
    CHECK(parallel_form_factor(1, 1) == doctest::Approx(0.19982).epsilon(1e-4));
    CHECK(weighted / area == doctest::Approx(parallel_form_factor(1, 1)).epsilon(5e-3));
}

TEST_CASE("indirect light: the same image at 1, 2 and 3 threads, and light where direct has none") {
    // A lamp over a floor, with a wall beside; a ceiling that only indirect light reaches.
    const std::string objects =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey", {{-2, 2, -2}, {2, 2, -2}, {2, 2, 2}, {-2, 2, 2}}) + "," +
        polygon_json("lamp",
                     {{-0.3, 1.0, -0.3}, {0.3, 1.0, -0.3}, {0.3, 1.0, 0.3}, {-0.3, 1.0, 0.3}});
    Scene scene =
        scene_from_json(scene_json(objects, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    scene.camera.eye = Vec3(0, 1.5, -1.9);
    scene.camera.look_at = Vec3(0, 2, 0);
    RenderOptions options;
    options.threads = 1;
    const RenderResult one = render_image(scene, options);
    options.threads = 2;
    const RenderResult two = render_image(scene, options);
    options.threads = 3;
    const RenderResult three = render_image(scene, options);
    CHECK(one.image.pixels == two.image.pixels);
    CHECK(one.image.pixels == three.image.pixels);
    CHECK(one.stats.gathers > 0);
    CHECK(one.stats.radiosity.patches > 0);
    // The lamp emits downwards only: the ceiling is lit only by the floor.
    scene.render.indirect = IndirectKind::none;
    const Image direct = render_image(scene, options).image;
    double with = 0.0, without = 0.0;
    for (size_t i = 0; i < direct.pixels.size(); ++i) {
        with += one.image.pixels[i];
        without += direct.pixels[i];
    }
    CHECK(without == 0.0);
    CHECK(with > 0.0);
}

TEST_CASE("the final gather is the sum of dF times reflected() at each pixel's point") {
    // Radiosity that varies over the floor and the walls; gathers at several points one after
    // the other on one thread's maps, each against the same sum taken with reflected() (in
    // double) at the world point each pixel sees.
    const std::string objects =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey", {{-2, 0, 2}, {-2, 2, 2}, {2, 2, 2}, {2, 0, 2}}) + "," +
        polygon_json("grey", {{-2, 2, -2}, {2, 2, -2}, {2, 2, 2}, {-2, 2, 2}}) + "," +
        polygon_json("lamp",
                     {{-0.3, 1.0, -0.3}, {0.3, 1.0, -0.3}, {0.3, 1.0, 0.3}, {-0.3, 1.0, 0.3}});
    const Scene scene =
        scene_from_json(scene_json(objects, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    const std::unique_ptr<RenderContext> ctx = make_render_context(scene, VspKind::raster);
    REQUIRE(ctx->radiosity);
    HemicubeState state, reference_state;
    GatherMaps maps;
    RasterStats stats;
    const Vec3 points[] = {{0.5, 0.0, 0.3}, {-1.2, 0.0, 1.1}, {0.1, 1.9, -0.4}, {0.5, 0.0, 0.3}};
    const Vec3 normals[] = {{0, 1, 0}, {0, 1, 0}, {0, -1, 0}, {0, 1, 0}};
    for (int i = 0; i < 4; ++i) {
        CAPTURE(i);
        const double angle = 0.7 * i;
        const Rgb gathered = gather_reflected_radiosity(
            *ctx->radiosity, *ctx->gather_vsp, *ctx->gather_dff, ctx->gather_points, ctx->gather,
            points[i], normals[i], angle, state, maps, stats);
        const Frame frame = rotate_about_normal(make_frame(normals[i]), angle);
        const Vec3 eye = points[i] + ctx->gather.offset * normals[i];
        ctx->vsp->render(make_hemicube_view(eye, frame, ctx->gather.n, ctx->gather.near),
                         reference_state.faces, reference_state.scratch, stats);
        Rgb expected(0.0);
        for (int f = 0; f < kHemicubeFaces; ++f) {
            const RasterTarget& target = reference_state.faces[f];
            for (size_t k = 0; k < target.id.size(); ++k) {
                const uint32_t stored = target.id[k];
                if (stored == kNoId) continue;
                const Vec3 x = eye + frame.to_world(ctx->gather_points.unit_point[f][k] /
                                                    double(target.depth[k]));
                expected += ctx->gather_dff->face[f][k] *
                            ctx->radiosity->reflected(ctx->emitters.polygon(stored),
                                                      seen_from_back(stored) ? 1 : 0, x);
            }
        }
        CHECK(expected.r > 0.0);
        for (int c = 0; c < 3; ++c)
            CHECK(std::abs(gathered[c] - expected[c]) <= 1e-5 * expected[c]);
    }
}

TEST_CASE("energy: light emitted is light absorbed plus light that leaves the open scene") {
    // A lamp between a floor and a tilted board, open to the sky on every side.
    const std::string objects =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey", {{-1, 2, -1}, {1, 2.5, -1}, {1, 2.5, 1}, {-1, 2, 1}}) + "," +
        polygon_json("lamp2",
                     {{-0.3, 1.0, -0.3}, {0.3, 1.0, -0.3}, {0.3, 1.0, 0.3}, {-0.3, 1.0, 0.3}});
    const Scene scene = scene_from_json(scene_json(
        objects, R"({"indirect": "radiosity", "patch_size": 0.25, "radiosity_tolerance": 1e-7})"));
    const auto ctx = make_render_context(scene, VspKind::raster);
    const Radiosity& r = *ctx->radiosity;
    double emitted = 0.0, absorbed = 0.0, escaped = 0.0;
    for (size_t i = 0; i < r.patch_count(); ++i) {
        for (int side = 0; side < 2; ++side) {
            const double a = r.patch_area(i);
            emitted += a * r.emission(i, side).b;
            absorbed += a * (1.0 - r.reflectance(i, side).b) * r.incident(i, side).b;
            escaped += a * r.radiosity(i, side).b * (1.0 - r.form_factor_total(i, side));
        }
    }
    MESSAGE("emitted ", emitted, ", absorbed ", absorbed, ", escaped ", escaped);
    CHECK(emitted > 0.0);
    CHECK(absorbed > 0.05 * emitted);
    // The hemi-cubes' form factors are reciprocal only up to their resolution.
    CHECK(absorbed + escaped == doctest::Approx(emitted).epsilon(1e-2));
}

TEST_CASE("the pre-pass takes its patches' direct light from the render's direct term") {
    // A small lamp high over a floor: a few pixels of the patches' n = 32 hemi-cubes. The floor
    // sees nothing that reflects, so the light arriving at each of its patches is direct alone.
    const Scene scene = floor_scene(
        polygon_json("lamp", {{-0.1, 3, -0.1}, {0.1, 3, -0.1}, {0.1, 3, 0.1}, {-0.1, 3, 0.1}}));
    const auto ctx = make_render_context(scene, VspKind::raster);
    const Radiosity& r = *ctx->radiosity;
    const ExactDirectLight exact(scene);
    const Vec3 up(0, 1, 0);
    RadiosityParams pixels_only;  // (no `direct`: the hemi-cubes' pixels that see the lamp)
    pixels_only.patch_size = radiosity_patch_size(scene);
    pixels_only.offsets = ctx->hemicube;
    const Radiosity from_pixels =
        solve_radiosity(scene, *ctx->gather_vsp, ctx->emitters, pixels_only);
    REQUIRE(from_pixels.patch_count() == r.patch_count());
    int floor_patches = 0;
    double largest_pixel_error = 0.0;
    for (size_t i = 0; i < r.patch_count(); ++i) {
        if (r.emission(i, 0) != Rgb(0.0)) continue;
        ++floor_patches;
        const Vec3 p = r.patch_centre(i);
        const double want = exact.irradiance(p + ctx->hemicube.offset * up, up).g;
        REQUIRE(want > 0.0);
        CHECK(r.incident(i, 0).g == want);
        largest_pixel_error =
            std::max(largest_pixel_error, std::abs(from_pixels.incident(i, 0).g / want - 1.0));
    }
    CHECK(floor_patches > 50);
    MESSAGE("largest error of the pixels alone: ", largest_pixel_error);
    CHECK(largest_pixel_error > 0.05);  // what the direct term is there for
}

TEST_CASE("a box standing on the floor does not darken the floor outside it") {
    // Patches whose centres lie under the box see only the inside of its faces: they are
    // dark, and must not pull down the floor just outside the box, where the lamp shines.
    const Scene scene = floor_scene(
        R"({"type": "box", "material": "grey", "min": [-0.5, 0, -0.5], "max": [0.5, 1, 0.5]},)" +
        polygon_json("lamp", {{1.2, 3, -0.3}, {1.8, 3, -0.3}, {1.8, 3, 0.3}, {1.2, 3, 0.3}}));
    const auto ctx = make_render_context(scene, VspKind::raster);
    const Radiosity& r = *ctx->radiosity;
    const ExactDirectLight exact(scene);
    const Vec3 up(0, 1, 0);
    const int floor = 0;
    REQUIRE(scene.polygons[floor].normal.y > 0.99);
    const Vec3 under(0.1, 0, 0.1);
    const Vec3 lit_far(1.5, 0, 0.2);
    // (Dark, but not black: the box's inner faces see the floor's open patches at its edges.)
    CHECK(r.radiosity(r.patch_at(floor, under), 0).g <
          0.05 * r.radiosity(r.patch_at(floor, lit_far), 0).g);
    // Along the box's lit side, a hundredth of its width out: the light reflected straight
    // from the lamp, to within the patches' linear interpolation (a tenth here; with the
    // box's shadow spread a patch out, a third less).
    for (const Vec3& near :
         {Vec3(0.51, 0, 0.0), Vec3(0.51, 0, 0.37), Vec3(0.51, 0, -0.29), Vec3(0.51, 0, 0.45)}) {
        CAPTURE(near);
        const double direct = 0.5 * exact.irradiance(near + ctx->hemicube.offset * up, up).g;
        REQUIRE(direct > 0.0);
        CHECK(r.reflected(floor, 0, near).g >= 0.9 * direct);
    }
}

TEST_CASE("the pre-pass reports its progress, and a cancel flag stops it") {
    const Scene scene =
        scene_from_json(furnace_json(0.8, 0.6, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    RenderOptions options;
    std::vector<double> fractions;
    options.prepass_progress = [&](double f) { fractions.push_back(f); };
    render_image(scene, options);
    REQUIRE(!fractions.empty());
    CHECK(std::is_sorted(fractions.begin(), fractions.end()));
    CHECK(fractions.front() > 0.0);
    CHECK(fractions.back() == 1.0);
    std::atomic<bool> cancel{true};
    options.cancel = &cancel;
    fractions.clear();
    CHECK_THROWS_AS(render_image(scene, options), RenderCancelled);
    CHECK((fractions.empty() || fractions.back() < 1.0));
}

TEST_CASE("the pre-pass runs on the render's threads, as many as asked") {
    const Scene scene =
        scene_from_json(furnace_json(0.8, 0.6, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    for (int threads : {1, 3}) {
        CAPTURE(threads);
        RenderOptions options;
        options.threads = threads;
        int most = 0;
        options.prepass_progress = [&](double) {
            most = std::max(most, tbb::this_task_arena::max_concurrency());
        };
        render_image(scene, options);
        CHECK(most == threads);
    }
}

TEST_CASE("the memory estimate counts the form factors, near what the solution holds") {
    const Scene scene =
        scene_from_json(furnace_json(0.8, 0.6, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    const MemoryEstimate with = estimate_memory(scene, false, 1);
    Scene direct = scene;
    direct.render.indirect = IndirectKind::none;
    const MemoryEstimate without = estimate_memory(direct, false, 1);
    CHECK(without.radiosity == 0.0);
    CHECK(with.total > without.total);
    // What the solution's rows hold (8 bytes an entry).
    const auto ctx = make_render_context(scene, VspKind::raster);
    const double held = 8.0 * double(ctx->radiosity->stats().form_factors);
    CHECK(with.radiosity > 0.5 * held);
    CHECK(with.radiosity < 3.0 * held);
    CHECK(radiosity_bytes_bound(ctx->radiosity->patch_count(), 32) >= held);
}

TEST_CASE("radiosity's triangle-ID scene is the render's own under other IDs") {
    // Polygons of several triangles, and a lamp that is not the first polygon, so that the
    // render's IDs (emitters first) differ from both polygon and triangle indices.
    const std::string objects =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {0, 0, 3}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey", {{-2, 0, 2}, {-2, 2, 2}, {2, 2, 2}, {2, 0, 2}}) + "," +
        polygon_json("lamp",
                     {{-0.3, 1.0, -0.3}, {0.3, 1.0, -0.3}, {0.3, 1.0, 0.3}, {-0.3, 1.0, 0.3}});
    const Scene scene =
        scene_from_json(scene_json(objects, R"({"indirect": "radiosity", "patch_size": 0.5})"));
    const auto ctx = make_render_context(scene, VspKind::raster);
    REQUIRE(ctx->gather_vsp);
    const RasterScene plain = make_raster_scene(scene, ctx->emitters.raster_id);
    const RasterScene& rs = ctx->raster;
    const RasterScene& tri = ctx->gather_raster;
    REQUIRE(rs.triangles == scene.triangles.size());
    REQUIRE(tri.triangles == rs.triangles);
    // The render's scene is bit for bit the one it builds without radiosity.
    CHECK(rs.id == plain.id);
    for (const auto* s : {&rs, &tri}) {
        CHECK(std::equal(s->vx.begin(), s->vx.end(), plain.vx.begin(), plain.vx.end()));
        CHECK(std::equal(s->vy.begin(), s->vy.end(), plain.vy.begin(), plain.vy.end()));
        CHECK(std::equal(s->vz.begin(), s->vz.end(), plain.vz.begin(), plain.vz.end()));
        CHECK(s->i0 == plain.i0);
        CHECK(s->i1 == plain.i1);
        CHECK(s->i2 == plain.i2);
        CHECK(s->clusters.size() == plain.clusters.size());
    }
    // Each triangle of the copy names itself, and its polygon's ID is the render's.
    std::vector<uint32_t> seen;
    for (size_t i = 0; i < tri.triangles; ++i) {
        REQUIRE(tri.id[i] < scene.triangles.size());
        seen.push_back(tri.id[i]);
        CHECK(rs.id[i] == ctx->emitters.raster_id[scene.triangles[tri.id[i]].polygon]);
    }
    std::sort(seen.begin(), seen.end());
    CHECK(std::adjacent_find(seen.begin(), seen.end()) == seen.end());
    // Without radiosity there is no copy.
    Scene direct = scene;
    direct.render.indirect = IndirectKind::none;
    CHECK_FALSE(make_render_context(direct, VspKind::raster)->gather_vsp);
}

TEST_CASE("a mesh's small polygons are grouped into patches, and bounce as fine patches do") {
    // A floor of 10 x 10 quads (a mesh) under a lamp that shines down, with a ceiling that only
    // the floor's bounced light reaches. With patches of 0.8, each quad (0.2 x 0.2) is under
    // kGroupArea of a patch: the quads join the groups of the grid cells (of 0.7 x 0.8) their
    // centres fall in, 4 x 4 over the floor, not 100 patches of their own. The ceiling's light
    // is measured against the same floor as one polygon with patches of 0.1, and against that
    // polygon with patches of 0.8, the same patch size: measured, the grouped floor is off by
    // 1.3% on average and 12.8% at its worst point, the polygon at 0.8 by 0.5% and 13.7%. The
    // test asks 2x the grouped mean, and a worst point within 1.25x the polygon's. (Groups
    // of whole 0.8 cells, 3 x 3, were off by 4.0% and 20%.)
    const std::string lamp = polygon_json(
        "lamp", {{-0.2, 1.0, -0.2}, {0.2, 1.0, -0.2}, {0.2, 1.0, 0.2}, {-0.2, 1.0, 0.2}});
    const std::string ceiling =
        polygon_json("grey", {{-1, 2, -1}, {1, 2, -1}, {1, 2, 1}, {-1, 2, 1}});
    auto render = [](double patch) {
        return R"({"indirect": "radiosity", "integrator": "exact", "patch_size": )" +
               std::to_string(patch) + "}";
    };
    const Scene mesh = load_scene_from_text(
        scene_json(R"({"type": "mesh", "file": "grid_floor.obj", "material": "grey"},)" + ceiling +
                       "," + lamp,
                   render(0.8)),
        "test.json", HCRT_TEST_DATA_DIR);
    auto plain = [&](double patch) {
        return scene_from_json(
            scene_json(polygon_json("grey", {{-1, 0, -1}, {-1, 0, 1}, {1, 0, 1}, {1, 0, -1}}) +
                           "," + ceiling + "," + lamp,
                       render(patch)));
    };
    const Scene coarse = plain(0.8), fine = plain(0.1);
    const auto a = make_render_context(mesh, VspKind::raster);
    const auto b = make_render_context(coarse, VspKind::raster);
    const auto c = make_render_context(fine, VspKind::raster);
    const Radiosity& ra = *a->radiosity;
    REQUIRE(mesh.polygons.size() == 102);
    size_t floor_patches = 0;
    double floor_area = 0.0;
    for (size_t i = 0; i < ra.patch_count(); ++i) {
        if (ra.patch_polygon(i) >= 100) continue;
        ++floor_patches;
        floor_area += ra.patch_area(i);
    }
    CHECK(floor_patches == 16);
    CHECK(floor_area == doctest::Approx(4.0).epsilon(1e-12));
    CHECK(ra.stats().patches == radiosity_patch_count(mesh, 0.8));
    // The ceiling faces down: its front (side 0) looks at the floor.
    auto errors = [&](const Radiosity& r, int polygon) {
        double worst = 0.0, sum = 0.0, sum_ref = 0.0;
        for (double x = -0.9; x < 1.0; x += 0.3) {
            for (double z = -0.9; z < 1.0; z += 0.3) {
                const Vec3 p(x, 2.0, z);
                const double v = r.reflected(polygon, 0, p).g;
                const double ref = c->radiosity->reflected(1, 0, p).g;
                REQUIRE(ref > 0.0);
                worst = std::max(worst, std::abs(v / ref - 1.0));
                sum += v;
                sum_ref += ref;
            }
        }
        return std::array<double, 2>{std::abs(sum / sum_ref - 1.0), worst};
    };
    const auto grouped = errors(ra, 100), polygon = errors(*b->radiosity, 1);
    MESSAGE("grouped: mean ", grouped[0], ", worst ", grouped[1],
            "; one polygon at 0.8: ", polygon[0], ", ", polygon[1]);
    CHECK(grouped[0] < 0.026);
    CHECK(grouped[1] < 1.25 * polygon[1]);
}
