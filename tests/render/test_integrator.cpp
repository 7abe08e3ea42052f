// The integrator: primary visibility, determinism, crops, cancellation and image content.

#include <doctest/doctest.h>

#include "core/random.h"
#include "render/integrator.h"
#include "render/item_buffer_box.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// A room with a light, a box, a sphere and a mirror: something of everything.
std::string busy_scene(const std::string& render) {
    const std::string objects =
        polygon_json("grey", {{-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}}) + "," +
        polygon_json("grey", {{-3, 0, 3}, {3, 0, 3}, {3, 3, 3}, {-3, 3, 3}}) + "," +
        polygon_json("lamp",
                     {{-0.5, 2.9, -0.5}, {0.5, 2.9, -0.5}, {0.5, 2.9, 0.5}, {-0.5, 2.9, 0.5}}) +
        "," +
        R"({"type": "box", "material": "grey", "min": [-1.5, 0, -0.5], "max": [-0.5, 1, 0.5],
            "transform": {"rotate": {"axis": [0, 1, 0], "angle": 20}}},
           {"type": "sphere", "material": "glossy", "center": [1, 0.7, 0], "radius": 0.7, "tessellation": 16},
           {"type": "polygon", "material": "mirror", "vertices": [[2.5, 0.2, 2.9], [-1, 0.2, 2.9], [-1, 2, 2.9], [2.5, 2, 2.9]]})";
    return R"({"camera": {"eye": [0, 1.8, -4.5], "look_at": [0, 1.0, 0], "fov": 70, "resolution": [40, 30]},
      "render": )" +
           render + R"(,
      "materials": {"grey": {"diffuse": [0.6, 0.6, 0.6]}, "lamp": {"emission": [8, 8, 8]},
                    "mirror": {"specular": [0.9, 0.9, 0.9]},
                    "glossy": {"diffuse": [0.3, 0.1, 0.1], "specular": [0.4, 0.4, 0.4], "frustum": {"angle": 10, "resolution": 3}}},
      "objects": [)" +
           objects + "]}";
}

Image render(const Scene& scene, int threads, std::optional<PixelRect> crop = {}) {
    RenderOptions options;
    options.threads = threads;
    options.crop = crop;
    return render_image(scene, options).image;
}

}  // namespace

TEST_CASE("jittered primary samples find the same surface as brute-force ray casting") {
    Scene scene = scene_from_json(busy_scene("{}"));
    // Add a cloud of small triangles, some thinner than a lattice step.
    Rng rng(8);
    const int material = 0;
    scene.objects.push_back(Object{});
    for (int i = 0; i < 300; ++i) {
        Vec3 c;
        for (int k = 0; k < 3; ++k)
            c[k] = rng.uniform(-2.0, 2.0);
        c.y = std::abs(c.y) + 0.2;
        std::vector<Vec3> tri;
        for (int k = 0; k < 3; ++k) {
            Vec3 d;
            for (int a = 0; a < 3; ++a)
                d[a] = rng.uniform(-0.15, 0.15);
            tri.push_back(c + d);
        }
        add_polygon(scene, static_cast<int>(scene.objects.size()) - 1, material, SurfacePart::plane,
                    tri);
    }
    finish_scene(scene);
    auto ctx = make_render_context(scene, VspKind::raster);
    ThreadState ts;
    const double step = 0.5;  // two lattice points per pixel
    const ItemBufferBox box =
        make_item_buffer_box(*ctx, 0.0, 0.0, step, 81, 61, ts.item_buffer, ts);
    RenderStats stats;
    int hits = 0;
    for (int i = 0; i < 20000; ++i) {
        const double x = rng.uniform(0, 40), y = rng.uniform(0, 30);
        const auto got = primary_hit(*ctx, box, x, y, -1, -1, stats);
        const auto truth = brute_force_closest_hit(scene, ctx->camera.ray(x, y), 0.0, kInfinity);
        REQUIRE(got.has_value() == truth.has_value());
        if (got) {
            ++hits;
            REQUIRE(got->polygon == static_cast<int>(truth->polygon));
        }
    }
    MESSAGE("from neighbours ", stats.primary_candidates, ", ray cast ", stats.primary_ray_cast);
    CHECK(hits > 10000);
    CHECK(stats.primary_candidates > stats.primary_ray_cast);
    CHECK(stats.primary_ray_cast > 0);
}

TEST_CASE("images are bit-identical at 1, 2 and 3 threads, and a crop renders the same pixels") {
    const Scene scene = scene_from_json(busy_scene(
        R"({"hemicube": 16, "xy_jitter": true, "orientation_jitter": true, "adaptive_depth": 2,
            "adaptive_threshold": 0.05, "grid": 2, "box": 8, "seed": 3, "clip": 4})"));
    const Image one = render(scene, 1);
    const Image two = render(scene, 2);
    const Image three = render(scene, 3);
    CHECK(one.pixels == two.pixels);
    CHECK(one.pixels == three.pixels);
    // A crop holds only its own pixels, placed in the frame, equal to the full image's.
    const Image cropped = render(scene, 2, PixelRect{5, 7, 23, 19});
    REQUIRE(cropped.width == 18);
    REQUIRE(cropped.height == 12);
    CHECK(cropped.x == 5);
    CHECK(cropped.y == 7);
    CHECK(cropped.full_width == 40);
    CHECK(cropped.full_height == 30);
    CHECK(cropped.pixels.size() == size_t{18} * 12 * 3);
    for (int y = 7; y < 19; ++y) {
        for (int x = 5; x < 23; ++x) {
            for (int c = 0; c < 3; ++c)
                REQUIRE(cropped.at(x - 5, y - 7)[c] == one.at(x, y)[c]);
        }
    }
    // Another seed gives another image.
    Scene other = scene;
    other.render.seed = 4;
    CHECK(render(other, 2).pixels != one.pixels);
    // The paper's full hemi-cubes too (the light-directed ones are the default).
    Scene full = scene;
    full.render.light_directed = false;
    const Image f1 = render(full, 1);
    CHECK(f1.pixels == render(full, 3).pixels);
    CHECK(f1.pixels != one.pixels);
    // And render.integrator = auto.
    Scene automatic = scene;
    automatic.render.integrator = IntegratorKind::automatic;
    const Image a1 = render(automatic, 1);
    CHECK(a1.pixels == render(automatic, 3).pixels);
    CHECK(a1.pixels != one.pixels);
}

TEST_CASE("the picture: light brightest, shadow darker than lit floor, mirror shows the room") {
    const Scene scene = scene_from_json(busy_scene(R"({"hemicube": 32})"));
    RenderOptions options;
    options.aovs = true;
    const RenderResult r = render_image(scene, options);
    const Image& img = r.image;
    REQUIRE(img.channel_count() == 15);
    auto ctx = make_render_context(scene, VspKind::raster);
    ThreadState ts;
    // Points on the floor: in the open, and right behind the box (away from the light).
    auto floor_value = [&](const Vec3& p) {
        return 0.6 * gather_direct_light(*ctx, ts, p, Vec3(0, 1, 0), 0).r;
    };
    const double lit = floor_value(Vec3(0.0, 0.0, -1.5));
    const double shadowed = floor_value(Vec3(-1.3, 0.0, 0.0) + Vec3(0.0, 0.0, 0.0));
    CHECK(lit > 0.1);
    CHECK(shadowed < 0.5 * lit);
    // The AOVs: object and polygon IDs are index + 1; the lamp is polygon 2.
    const int pid = img.channel_index("polygonID");
    float brightest = 0.0f;
    int lamp = 0;
    for (int y = 0; y < 30; ++y) {
        for (int x = 0; x < 40; ++x) {
            const float v = img.at(x, y)[0];
            brightest = std::max(brightest, v);
            if (img.at(x, y)[pid] == 3.0f) {
                ++lamp;
                CHECK(v == doctest::Approx(8.0).epsilon(1e-6));
            }
        }
    }
    CHECK(lamp > 0);
    CHECK(brightest == doctest::Approx(8.0).epsilon(1e-6).scale(0));
    // The mirror (object 5) has no diffuse term: its pixels are its reflectance times what
    // the reflected rays see. They see the lit room (not black), and with the reflectance
    // halved every one of them halves, to float rounding.
    const int oid = img.channel_index("objectID");
    Scene dimmer = scene;
    for (Material& m : dimmer.materials)
        if (m.name == "mirror") m.specular *= 0.5;
    const Image half = render_image(dimmer, options).image;
    int mirror = 0;
    double sum = 0.0;
    for (int y = 0; y < 30; ++y) {
        for (int x = 0; x < 40; ++x) {
            if (img.at(x, y)[oid] != 6.0f) continue;
            ++mirror;
            sum += img.at(x, y)[0];
            const float full = img.at(x, y)[0];
            CHECK(std::abs(half.at(x, y)[0] - 0.5f * full) <= 1e-6f * full);
        }
    }
    REQUIRE(mirror > 25);  // 34 of the 40 x 30 pixels
    CHECK(sum / mirror > 0.05);
    CHECK(r.stats.hemicubes > 0);
    CHECK(r.stats.frusta > 0);
    CHECK(r.stats.samples == 40 * 30);
}

TEST_CASE("a render can be cancelled from its progress callback") {
    const Scene scene = scene_from_json(busy_scene(R"({"box": 8})"));
    RenderOptions options;
    int calls = 0;
    options.progress = [&](double fraction) {
        ++calls;
        CHECK(fraction > 0.0);
        CHECK(fraction <= 1.0);
        return calls < 3;
    };
    CHECK_THROWS_AS(render_image(scene, options), RenderCancelled);
    CHECK(calls >= 3);
}

TEST_CASE("a render stops inside an item-buffer box once its cancel flag is set") {
    // One box covers the whole image: a flag read only between boxes could stop nothing.
    const Scene scene = scene_from_json(busy_scene(R"({"box": 1024})"));
    std::atomic<bool> cancel{true};
    RenderOptions options;
    options.cancel = &cancel;
    int calls = 0;
    options.progress = [&](double) {
        ++calls;
        return true;
    };
    CHECK_THROWS_AS(render_image(scene, options), RenderCancelled);
    CHECK(calls == 0);  // no box finished
    cancel = false;
    CHECK_NOTHROW(render_image(scene, options));
    CHECK(calls == 1);
}

TEST_CASE("adaptive supersampling subdivides dim scenes on display values, not on linear ones") {
    // A light of emission 0.05: no value in the image is above it. On linear values no
    // corner difference reaches 0.08; on display values (sRGB) the shadow's edges do.
    Scene scene = scene_from_json(busy_scene(
        R"({"hemicube": 16, "adaptive_depth": 2, "adaptive_threshold": 0.08, "seed": 3})"));
    for (Material& m : scene.materials)
        m.emission *= 0.05 / std::max(max_component(m.emission), 1e-30);
    RenderOptions options;
    options.threads = 2;
    scene.render.adaptive_measure = AdaptiveMeasure::linear;
    const RenderResult linear = render_image(scene, options);
    scene.render.adaptive_measure = AdaptiveMeasure::display;
    const RenderResult display = render_image(scene, options);
    float brightest = 0.0f;
    for (float v : linear.image.pixels)
        brightest = std::max(brightest, v);
    CHECK(brightest <= 0.05f);  // (the light itself)
    CHECK(linear.stats.subdivisions == 0);
    CHECK(display.stats.subdivisions > 20);
}
