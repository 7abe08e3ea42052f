// Reflection frusta, eq. (5): lobe weights and perfect mirrors.

#include <doctest/doctest.h>

#include "render/direct/reflection_frustum.h"
#include "render/integrator.h"
#include "render/item_buffer_box.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

TEST_CASE("lobe weights are normalized, symmetric and peak at the mirror direction") {
    for (int k : {1, 2, 3, 5, 8}) {
        for (double angle_deg : {2.0, 10.0, 40.0}) {
            for (double e : {1.0, 50.0, 1000.0}) {
                const ReflectionFrustum f = make_reflection_frustum(radians(angle_deg), k, e);
                double sum = 0.0;
                for (double w : f.weight)
                    sum += w;
                CHECK(sum == doctest::Approx(1.0).epsilon(1e-12));
                for (int j = 0; j < k; ++j) {
                    for (int i = 0; i < k; ++i) {
                        const double w = f.weight[j * k + i];
                        CHECK(w == doctest::Approx(f.weight[j * k + (k - 1 - i)]).epsilon(1e-12));
                        CHECK(w == doctest::Approx(f.weight[i * k + j]).epsilon(1e-12));
                        CHECK(w <= f.weight[(k / 2) * k + k / 2] * (1 + 1e-12));
                        CHECK(glm::length(f.direction[j * k + i]) == doctest::Approx(1.0));
                    }
                }
            }
        }
    }
    const ReflectionFrustum mirror = make_reflection_frustum(0.0, 1, 0.0);
    CHECK(mirror.weight[0] == 1.0);
    CHECK(mirror.direction[0] == Vec3(0, 0, 1));
    CHECK(mirror_direction(Vec3(1, -1, 0), Vec3(0, 1, 0)) == Vec3(1, 1, 0));
}

TEST_CASE("a perfect mirror reproduces the mirrored values") {
    // A mirror floor; above it a lamp facing down and a lit grey wall. The camera looks down at
    // the floor: every pixel's value is 0.8 times what its mirrored ray sees.
    const std::string objects =
        polygon_json("mirror", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + "," +
        polygon_json("lamp", {{-1, 3, 1}, {1, 3, 1}, {1, 3, 3}, {-1, 3, 3}}) + "," +
        polygon_json("grey", {{-3, 0.5, 4}, {3, 0.5, 4}, {3, 3, 4}, {-3, 3, 4}});
    const std::string json =
        R"({"camera": {"eye": [0, 2, -4], "look_at": [0, 0, 2], "fov": 50, "resolution": [48, 48]},
      "render": {"hemicube": 32},
      "materials": {"grey": {"diffuse": [0.6, 0.5, 0.4]}, "lamp": {"emission": [5, 5, 5]},
                    "mirror": {"specular": [0.8, 0.8, 0.8]}},
      "objects": [)" +
        objects + "]}";
    const Scene scene = scene_from_json(json);
    RenderOptions options;
    options.threads = 1;
    const RenderResult r = render_image(scene, options);
    // The reference: trace the mirrored ray exactly and shade what it hits.
    auto ctx = make_render_context(scene, VspKind::raster);
    ThreadState ts;
    int lamp_pixels = 0, wall_pixels = 0;
    for (int y = 0; y < 48; ++y) {
        for (int x = 0; x < 48; ++x) {
            const Ray ray = ctx->camera.ray(x + 0.5, y + 0.5);
            const auto floor = ctx->caster.closest_hit(ray, 0, kInfinity);
            if (!floor || floor->polygon != 0) continue;
            const Vec3 m = ray.origin + floor->t * ray.dir;
            const Vec3 dir = mirror_direction(glm::normalize(ray.dir), Vec3(0, 1, 0));
            const Ray reflected{m + ctx->hemicube.offset * Vec3(0, 1, 0), dir};
            const auto seen = ctx->caster.closest_hit(reflected, 0, kInfinity);
            Rgb expected(0.0);
            if (seen) {
                SurfaceHit h;
                REQUIRE(intersect_surface(scene, static_cast<int>(seen->polygon), reflected, &h));
                expected = 0.8 * shade(*ctx, ts, h, dir, 1, 0);
                lamp_pixels += seen->polygon == 1;
                wall_pixels += seen->polygon == 2;
            }
            const float* p = r.image.at(x, y);
            CHECK(p[0] == doctest::Approx(expected.r).epsilon(1e-4));
            CHECK(p[2] == doctest::Approx(expected.b).epsilon(1e-4));
            if (seen && seen->polygon == 1) CHECK(p[1] == doctest::Approx(4.0).epsilon(1e-6));
        }
    }
    CHECK(lamp_pixels > 10);
    CHECK(wall_pixels > 50);
}

TEST_CASE("a fuzzy reflection blurs a sharp edge between the mirror's extremes") {
    // The glossy floor reflects the lamp's edge: the reflected intensity falls off gradually.
    const std::string objects =
        polygon_json("glossy", {{-4, 0, -4}, {-4, 0, 8}, {4, 0, 8}, {4, 0, -4}}) + "," +
        polygon_json("lamp2", {{-6, 3, 2}, {0, 3, 2}, {0, 3, 8}, {-6, 3, 8}});
    const Scene scene = scene_from_json(scene_json(objects));
    auto ctx = make_render_context(scene, VspKind::raster);
    ThreadState ts;
    // Points on the floor under the lamp's edge x = 0: mirrored rays straight up.
    auto value = [&](double x) {
        SurfaceHit h;
        h.polygon = 0;
        h.position = Vec3(x, 0, 5);
        h.normal = Vec3(0, 1, 0);
        return shade(*ctx, ts, h, Vec3(0, -1, 0), 0, 7).r;
    };
    const double inside = value(-1.5), edge = value(0.0), outside = value(1.5);
    CHECK(inside == doctest::Approx(0.5 * 2.0).epsilon(1e-9));
    CHECK(outside == 0.0);
    // A 4 x 4 frustum straight up over the lamp's edge: exactly the two columns x < 0 see it,
    // half the (symmetric) weight.
    CHECK(edge == doctest::Approx(0.5).epsilon(1e-9));
}
