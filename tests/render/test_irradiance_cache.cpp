// The irradiance cache over the final gather (render/indirect/irradiance_cache.h): its
// gradients against closed forms, its records against the full gather, a furnace, creases,
// and the same records at any thread count.

#include <doctest/doctest.h>

#include <tbb/task_arena.h>

#include <cmath>

#include "core/form_factor.h"
#include "raster/view.h"
#include "render/indirect/irradiance_cache.h"
#include "render/integrator.h"
#include "render/render_context.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// What a hemi-cube of `table` at the origin (normal +z) sees of a square of radiosity 1 lying
// in the plane z = h over [x0, x0 + 1] x [y0, y0 + 1], and nothing else: the pixels' values
// and inverse distances.
struct SeenSquare {
    std::array<std::vector<float>, 3> value;
    std::vector<float> inverse_distance;
};

SeenSquare see_square(const GradientTable& table, double x0, double y0, double h) {
    SeenSquare s;
    for (auto& v : s.value)
        v.assign(table.padded, 0.0f);
    s.inverse_distance.assign(table.padded, 0.0f);
    const int n = table.n;
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int height = f == 0 ? n : n / 2;
        for (int j = 0; j < height; ++j) {
            for (int i = 0; i < n; ++i) {
                const Vec3 d = hemicube_pixel_direction(f, n, i, j);
                if (!(d.z > 0.0)) continue;
                const double t = h / d.z;
                const double x = t * d.x, y = t * d.y;
                if (x < x0 || x > x0 + 1.0 || y < y0 || y > y0 + 1.0) continue;
                const size_t k = table.offset[f] + size_t(j) * n + i;
                for (auto& v : s.value)
                    v[k] = 1.0f;
                s.inverse_distance[k] = static_cast<float>(1.0 / t);
            }
        }
    }
    return s;
}

// The square's form factor from p with normal m, by Lambert's formula.
double square_form_factor(const Vec3& p, const Vec3& m, double x0, double y0, double h) {
    const std::vector<Vec3> square = {
        {x0, y0, h}, {x0 + 1, y0, h}, {x0 + 1, y0 + 1, h}, {x0, y0 + 1, h}};
    return std::abs(polygon_form_factor(p, m, square));
}

// Relative difference of two vectors: |a - b| / |b|.
double relative(const Vec3& a, const Vec3& b) {
    return glm::length(a - b) / glm::length(b);
}

}  // namespace

TEST_CASE("irradiance gradients of a hemi-cube match the square's form factor's derivatives") {
    // A unit square of radiosity 1 off to one side above the point: its form factor, and how
    // it changes as the point moves (translation) and as its normal turns (rotation), by
    // central differences of Lambert's formula. The hemi-cube's sum and gradients come from
    // its pixels alone, so they carry the pixels' aliasing of the square's outline, which
    // falls with n. Measured over the four squares: at n = 256 the sum within 0.82%, the
    // translation gradient within 0.81% and the rotation gradient within 0.59%; at n = 64
    // the translation within 3.4%. Tolerances are twice those. (Edge normals taken along the
    // step between pixel centres, not across the edge, left the translation 5% to 55% off at
    // every n.)
    struct Case {
        double x0, y0, h;
    };
    const Case cases[] = {{-0.4, -0.3, 1.5}, {0.2, -0.3, 1.0}, {-1.4, 0.5, 0.8}, {0.6, 0.9, 1.5}};
    const double delta = 1e-5;
    const GradientTable coarse = make_gradient_table(64, FormFactorRule::exact);
    const GradientTable fine = make_gradient_table(256, FormFactorRule::exact);
    for (const Case& c : cases) {
        CAPTURE(c.x0);
        CAPTURE(c.y0);
        const Vec3 z(0, 0, 1);
        const double f = square_form_factor(Vec3(0.0), z, c.x0, c.y0, c.h);
        Vec3 translation, rotation;
        for (int a = 0; a < 3; ++a) {
            Vec3 e(0.0);
            e[a] = delta;
            translation[a] = (square_form_factor(e, z, c.x0, c.y0, c.h) -
                              square_form_factor(-e, z, c.x0, c.y0, c.h)) /
                             (2 * delta);
            // A turn of the normal by the rotation vector e: n' = n + e x n.
            rotation[a] = (square_form_factor(Vec3(0.0), glm::normalize(z + glm::cross(e, z)), c.x0,
                                              c.y0, c.h) -
                           square_form_factor(Vec3(0.0), glm::normalize(z - glm::cross(e, z)), c.x0,
                                              c.y0, c.h)) /
                          (2 * delta);
        }
        const SeenSquare seen = see_square(fine, c.x0, c.y0, c.h);
        const GatherGradients g = gather_gradients(fine, seen.value, seen.inverse_distance);
        CHECK(g.sum.r == doctest::Approx(f).epsilon(0.0164).scale(0));
        CHECK(relative(g.translation[0], translation) < 0.0162);
        CHECK(relative(g.rotation[0], rotation) < 0.0118);
        // The three channels saw the same values.
        CHECK(g.translation[2] == g.translation[0]);
        CHECK(g.rotation[1] == g.rotation[0]);
        const SeenSquare seen64 = see_square(coarse, c.x0, c.y0, c.h);
        const GatherGradients g64 = gather_gradients(coarse, seen64.value, seen64.inverse_distance);
        CHECK(relative(g64.translation[0], translation) < 0.068);
    }
}

namespace {

// A grey floor under a lamp, with a wall rising from its far edge at `crease` degrees from
// the floor's plane (90: upright), seen from above the floor's near end; bounced light with
// the cache at its defaults.
Scene crease_scene(double crease) {
    const double c = std::cos(radians(crease)), s = std::sin(radians(crease));
    // The wall: from the floor's far edge z = 2, leaning back from upright by 90 - crease.
    const std::string objects =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey",
                     {{-2, 0, 2}, {-2, 3 * s, 2 + 3 * c}, {2, 3 * s, 2 + 3 * c}, {2, 0, 2}}) +
        "," +
        polygon_json("lamp",
                     {{-0.3, 1.5, -0.3}, {0.3, 1.5, -0.3}, {0.3, 1.5, 0.3}, {-0.3, 1.5, 0.3}});
    Scene scene = scene_from_json(scene_json(
        objects, R"({"indirect": "radiosity", "patch_size": 0.5, "integrator": "exact"})"));
    scene.camera.eye = Vec3(0, 2.5, -3.5);
    scene.camera.look_at = Vec3(0, 0.5, 1.5);
    scene.camera.width = scene.camera.height = 64;
    return scene;
}

}  // namespace

TEST_CASE("irradiance cache: a furnace's records give every pixel its exact value") {
    // A closed box whose walls emit E and reflect rho: every point receives rho E / (1 - rho)
    // of bounced light from every direction, so each record holds it with zero gradients,
    // and interpolation returns it (measured: within 2e-7). The test asks 1e-3.
    const double e = 0.8, rho = 0.6;
    const Scene scene = scene_from_json(
        R"({"camera": {"eye": [0.2, 0.5, -0.3], "look_at": [0, 0.4, 0.6], "fov": 60, "resolution": [48, 36]},
            "render": {"indirect": "radiosity", "patch_size": 0.5, "radiosity_tolerance": 1e-6},
            "materials": {"wall": {"diffuse": [0.6, 0.6, 0.6], "emission": [0.8, 0.8, 0.8], "two_sided": true}},
            "objects": [{"type": "box", "material": "wall", "min": [-1, 0, -1], "max": [1, 1.5, 1]}]})");
    RenderOptions options;
    const RenderResult r = render_image(scene, options);
    CHECK(r.stats.irradiance.records > 0);
    CHECK(r.stats.interpolated > r.stats.gathers);
    double worst = 0.0;
    for (size_t p = 0; p < size_t(r.image.width) * r.image.height; ++p)
        worst = std::max(worst, std::abs(r.image.pixels[3 * p + 1] / (e / (1 - rho)) - 1.0));
    MESSAGE("largest relative error ", worst);
    CHECK(worst < 1e-3);
}

TEST_CASE("irradiance cache: the same records and image at 1 and 3 threads") {
    const Scene scene = crease_scene(90.0);
    RenderOptions options;
    options.threads = 1;
    const RenderResult one = render_image(scene, options);
    const auto ctx1 = [&] {
        tbb::task_arena arena(1);
        std::unique_ptr<RenderContext> c;
        arena.execute([&] { c = make_render_context(scene, VspKind::raster); });
        return c;
    }();
    const auto ctx3 = [&] {
        tbb::task_arena arena(3);
        std::unique_ptr<RenderContext> c;
        arena.execute([&] { c = make_render_context(scene, VspKind::raster); });
        return c;
    }();
    options.threads = 3;
    const RenderResult three = render_image(scene, options);
    CHECK(one.image.pixels == three.image.pixels);
    REQUIRE(ctx1->irradiance);
    const auto& a = ctx1->irradiance->records();
    const auto& b = ctx3->irradiance->records();
    REQUIRE(a.size() == b.size());
    CHECK(a.size() > 20);
    for (size_t i = 0; i < a.size(); ++i) {
        CHECK(a[i].p == b[i].p);
        CHECK(a[i].e == b[i].e);
        CHECK(a[i].translation[1] == b[i].translation[1]);
        CHECK(a[i].radius == b[i].radius);
    }
    CHECK(one.stats.interpolated > 0);
    CHECK(one.stats.interpolated == three.stats.interpolated);
}

TEST_CASE("irradiance cache: no record reaches across a crease or a step") {
    // Floor records against points on the wall near the crease, and against points on a
    // platform standing on the floor. At a crease of 30 degrees the plane test alone lets
    // far floor records reach wall points near the edge (their offset from the floor's plane
    // is under 0.15 of their distance): the normal's term must turn them away. Upright
    // walls are turned away by both.
    for (const double crease : {30.0, 90.0}) {
        CAPTURE(crease);
        const Scene scene = crease_scene(crease);
        const auto ctx = make_render_context(scene, VspKind::raster);
        REQUIRE(ctx->irradiance);
        std::vector<IrradianceRecord> floor;
        for (const IrradianceRecord& r : ctx->irradiance->records())
            if (r.n.y > 0.999) floor.push_back(r);
        REQUIRE(floor.size() > 10);
        const IrradianceCache floor_only(ctx->irradiance->accuracy(), floor);
        const double c = std::cos(radians(crease)), s = std::sin(radians(crease));
        const Vec3 wall_normal = glm::normalize(Vec3(0, c, -s));
        int reached_plane = 0;  // wall points whose floor records pass the plane test
        for (int i = 0; i <= 20; ++i) {
            for (const double up : {0.01, 0.05, 0.2}) {
                const Vec3 p(-1.5 + 0.15 * i, up * s, 2 + up * c);
                CHECK(floor_only.coverage(p, wall_normal) == 0.0);
                for (const IrradianceRecord& r : floor) {
                    const Vec3 d = p - r.p;
                    if (glm::length(d) < r.radius &&
                        std::abs(glm::dot(d, r.n)) < 0.15 * glm::length(d))
                        ++reached_plane;
                }
            }
        }
        if (crease < 45.0) CHECK(reached_plane > 0);
        // A step: points 0.05 above the floor (a platform's top), facing up like it.
        for (int i = 0; i <= 20; ++i) {
            const Vec3 p(-1.5 + 0.15 * i, 0.05, 0.3);
            CHECK(floor_only.coverage(p, Vec3(0, 1, 0)) == 0.0);
            // On the floor itself the records do cover it.
            CHECK(floor_only.coverage(Vec3(p.x, 0.0, p.z), Vec3(0, 1, 0)) > 0.0);
        }
    }
}

TEST_CASE("irradiance cache: within its measured error of a converged full gather") {
    // The crease scene, upright, its bounced light from the cache at its defaults and from a
    // full gather of n = 96 at every shaded point, at the same sample positions. Measured:
    // RMSE 0.086% of the mean, worst pixel 5.3% (at the crease); the full gather of the
    // default n = 12 is off by RMSE 0.48% and 7.0% at its worst pixel. The test asks 2x the
    // cache's figures, and that the cache is the closer of the two.
    Scene scene = crease_scene(90.0);
    scene.camera.width = scene.camera.height = 96;
    RenderOptions options;
    const RenderResult cached = render_image(scene, options);
    scene.render.irradiance_cache = false;
    const RenderResult full = render_image(scene, options);
    scene.render.gather_hemicube = 96;
    const RenderResult converged = render_image(scene, options);
    auto errors = [&](const Image& a) {
        double se = 0.0, sum = 0.0, worst = 0.0;
        const size_t n = converged.image.pixels.size();
        for (size_t i = 0; i < n; ++i) {
            const double d = a.pixels[i] - converged.image.pixels[i];
            se += d * d;
            sum += converged.image.pixels[i];
        }
        const double mean = sum / n;
        for (size_t i = 0; i < n; ++i)
            worst = std::max(worst, std::abs(a.pixels[i] - converged.image.pixels[i]) /
                                        std::max(double(converged.image.pixels[i]), 0.01 * mean));
        return std::array<double, 2>{std::sqrt(se / n) / mean, worst};
    };
    const auto cache_error = errors(cached.image), full_error = errors(full.image);
    MESSAGE("cache: RMSE ", cache_error[0], ", worst ", cache_error[1],
            "; full gather n = 12: ", full_error[0], ", ", full_error[1]);
    CHECK(cached.stats.interpolated > 4 * cached.stats.gathers);
    CHECK(cache_error[0] < 0.0018);
    CHECK(cache_error[1] < 0.107);
    CHECK(cache_error[0] < full_error[0]);
}
