// The hemi-cube sum of eq. (4) against analytic results (docs/reference.md).

#include <doctest/doctest.h>

#include "core/form_factor.h"
#include "core/random.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// A w x d rectangle light centred at `c`, facing down (-y).
std::string light_json(const Vec3& c, double w, double d, const std::string& material = "lamp") {
    return polygon_json(material, {c + Vec3(-w / 2, 0, -d / 2), c + Vec3(w / 2, 0, -d / 2),
                                   c + Vec3(w / 2, 0, d / 2), c + Vec3(-w / 2, 0, d / 2)});
}

// The paper's hemi-cube (eq. 4), not the light-directed one.
std::string render_block(int n) {
    return R"({"light_directed": false, "hemicube": )" + std::to_string(n) + "}";
}

double lambert(const Scene& s, int polygon, const Vec3& p, const Vec3& n) {
    std::vector<Vec3> v;
    for (int k = 0; k < s.polygons[polygon].vertex_count; ++k)
        v.push_back(s.polygon_vertex(polygon, k));
    return std::abs(polygon_form_factor(p, n, clip_polygon_to_halfspace(v, p, n)));
}

}  // namespace

TEST_CASE("inside a closed emitting enclosure the sum is exactly the emitter's intensity") {
    const Scene s = scene_from_json(scene_json(
        R"({"type": "box", "material": "lamp2", "min": [-1, -1, -1], "max": [2, 1.5, 1]})",
        render_block(32)));
    for (int n : {16, 32, 64}) {
        Scene t = s;
        t.render.hemicube = n;
        HemicubeProbe probe(t);
        Rng rng(n);
        for (int i = 0; i < 20; ++i) {
            Vec3 p, d;
            for (int k = 0; k < 3; ++k)
                p[k] = rng.uniform(-0.9, 0.9);
            for (int k = 0; k < 3; ++k)
                d[k] = rng.uniform(-1, 1);
            const Rgb e = probe(p, glm::normalize(d), rng.uniform(0, 6.28));
            CHECK(std::abs(e.r - 2.0) < 1e-6 * 2);
            CHECK(std::abs(e.g - 3.0) < 1e-6 * 3);
            CHECK(std::abs(e.b - 4.0) < 1e-6 * 4);
        }
    }
}

TEST_CASE("unoccluded square light: reference values and 1/n^2 convergence") {
    // 1 x 1 square at height 2 centred above p: F = 0.0734776 (docs/reference.md). Its edges
    // fall on pixel boundaries at n = 16, 32 and 64, so with exact delta form factors the
    // hemi-cube's sum is exact; with the classic pixel-centre rule it overshoots by about
    // 0.54 / n^2 of the hemisphere, +4.5e-3 (n = 16), +1.1e-3 (32), +2.8e-4 (64) here.
    const Vec3 p(0.0), up(0, 1, 0);
    CHECK(4 * corner_rectangle_form_factor(0.5, 0.5, 2.0) ==
          doctest::Approx(0.0734776).epsilon(1e-6).scale(0));
    double errors[3];
    int k = 0;
    for (int n : {16, 32, 64}) {
        CAPTURE(n);
        const std::string light = light_json(Vec3(0, 2, 0), 1, 1);
        const Scene exact_rule = scene_from_json(scene_json(light, render_block(n)));
        HemicubeProbe exact_probe(exact_rule);
        const double exact = lambert(exact_rule, 0, p, up);
        CHECK(exact == doctest::Approx(0.0734776).epsilon(1e-6).scale(0));
        CHECK(std::abs(exact_probe(p, up).r / exact - 1.0) < 1e-12);
        const Scene centre_rule = scene_from_json(scene_json(
            light, R"({"light_directed": false, "form_factors": "centre", "hemicube": )" +
                       std::to_string(n) + "}"));
        HemicubeProbe centre_probe(centre_rule);
        errors[k++] = centre_probe(p, up).r / exact - 1.0;
        MESSAGE("n = ", n, ": the centre rule's error ", errors[k - 1]);
    }
    // Measured: 4.48e-3, 1.113e-3, 2.78e-4; each within 5% of the reference, and the ratio of
    // successive errors within 5% of 4 (the 1/n^2 law).
    CHECK(errors[0] == doctest::Approx(4.5e-3).epsilon(0.05).scale(0));
    CHECK(errors[1] == doctest::Approx(1.1e-3).epsilon(0.05).scale(0));
    CHECK(errors[2] == doctest::Approx(2.8e-4).epsilon(0.05).scale(0));
    CHECK(errors[0] / errors[1] == doctest::Approx(4.0).epsilon(0.05).scale(0));
    CHECK(errors[1] / errors[2] == doctest::Approx(4.0).epsilon(0.05).scale(0));
}

TEST_CASE("unoccluded lights at several distances and tilts against Lambert's formula") {
    Rng rng(5);
    double previous = 1e9;
    for (int n : {16, 32, 64, 128}) {
        double worst = 0.0;
        for (int trial = 0; trial < 12; ++trial) {
            const double h = rng.uniform(0.8, 4.0);
            const double tilt = rng.uniform(-60, 60);
            std::string light =
                R"({"type": "polygon", "material": "lamp", "vertices": [[-0.6, 0, -0.4], [0.6, 0, -0.4], [0.6, 0, 0.4], [-0.6, 0, 0.4]],
                "transform": [{"rotate": {"axis": [1, 0, 0], "angle": )" +
                std::to_string(tilt) + R"(}}, {"translate": [)" +
                std::to_string(rng.uniform(-1, 1)) + ", " + std::to_string(h) + ", " +
                std::to_string(rng.uniform(-1, 1)) + "]}]}";
            const Scene s = scene_from_json(scene_json(light, render_block(n)));
            HemicubeProbe probe(s);
            const Vec3 p(0.0), up(0, 1, 0);
            // Only lights whose front faces p (the signed contour sum is then negative).
            std::vector<Vec3> v;
            for (int k = 0; k < 4; ++k)
                v.push_back(s.polygon_vertex(0, k));
            if (polygon_form_factor(p, up, clip_polygon_to_halfspace(v, p, up)) >= 0.0) continue;
            const double exact = lambert(s, 0, p, up);
            REQUIRE(exact > 0.002);
            worst = std::max(worst, std::abs(probe(p, up, rng.uniform(0, 6.28)).r / exact - 1.0));
        }
        // Pixel-centre sampling errs at the light's outline: about its perimeter over its
        // projected size in pixels, so it shrinks like 1/n for random placements (not 1/n^2,
        // which needs edges that line up as in the case above). Measured worst cases: 0.38,
        // 0.083, 0.030, 0.0099 for n = 16 to 128, from lights covering few pixels.
        CAPTURE(n);
        MESSAGE("n = ", n, ": worst relative error ", worst);
        CHECK(worst < 6.5 / n);
        CHECK(worst < previous);
        previous = worst;
    }
}

TEST_CASE("thin light: aligned aliasing and the orientation-jitter mean") {
    // docs/reference.md: a 0.1 x 2 light at h = 1 aligned with the grid: -100% (n = 16), +25% (32
    // and 64), -6% (128); with random rotations the mean converges.
    const Vec3 p(0.0), up(0, 1, 0);
    const double expected[] = {-1.0, 0.25, 0.25, -0.0625};
    int k = 0;
    for (int n : {16, 32, 64, 128}) {
        const Scene s =
            scene_from_json(scene_json(light_json(Vec3(0, 1, 0), 0.1, 2.0), render_block(n)));
        HemicubeProbe probe(s);
        const double exact = lambert(s, 0, p, up);
        CAPTURE(n);
        // Measured: -1, +0.2490, +0.2490, -0.0623 (within 0.4% of the reference); the test
        // asks 1%.
        CHECK(probe(p, up).r / exact - 1.0 ==
              doctest::Approx(expected[k++]).epsilon(0.01).scale(0));
        if (n == 32) {
            Rng rng(3);
            double sum = 0.0, sum2 = 0.0;
            const int count = 512;
            for (int i = 0; i < count; ++i) {
                const double e = probe(p, up, rng.uniform(0, 2 * kPi)).r / exact - 1.0;
                sum += e;
                sum2 += e * e;
            }
            const double mean = sum / count, spread = std::sqrt(sum2 / count - mean * mean);
            MESSAGE("n = 32 with orientation jitter: mean ", mean, ", spread ", spread);
            // Measured over these 512 turns: mean +2.03%, spread 6.48% (the reference's +2.7%
            // and 7.5% are over 16); the test asks the mean within [1%, 3%] and the spread
            // within 10% of what was measured.
            CHECK(mean > 0.01);
            CHECK(mean < 0.03);
            CHECK(spread == doctest::Approx(0.0648).epsilon(0.1).scale(0));
        }
    }
}

TEST_CASE("umbra is exactly dark, a full view equals the unoccluded value, half a light is half") {
    const Vec3 p(0.0), up(0, 1, 0);
    const std::string light = light_json(Vec3(0, 2, 0), 1.0, 1.0);
    const Scene open = scene_from_json(scene_json(light, render_block(32)));
    HemicubeProbe open_probe(open);
    const Rgb unoccluded = open_probe(p, up);
    REQUIRE(unoccluded.r > 0.05);

    const Scene umbra = scene_from_json(scene_json(
        light + "," + polygon_json("black", {{-2, 1, -2}, {-2, 1, 2}, {2, 1, 2}, {2, 1, -2}}),
        render_block(32)));
    HemicubeProbe umbra_probe(umbra);
    CHECK(umbra_probe(p, up) == Rgb(0.0));

    const Scene aside = scene_from_json(scene_json(
        light + "," + polygon_json("black", {{1.5, 1, -2}, {1.5, 1, 2}, {3, 1, 2}, {3, 1, -2}}),
        render_block(32)));
    HemicubeProbe aside_probe(aside);
    CHECK(aside_probe(p, up) == unoccluded);

    // An occluder whose edge lies in the plane x = 0 through p hides exactly the half x < 0
    // of a light centred above p; the hemi-cube grid is symmetric about that plane.
    const Scene half = scene_from_json(scene_json(
        light + "," + polygon_json("black", {{-3, 1, -3}, {-3, 1, 3}, {0, 1, 3}, {0, 1, -3}}),
        render_block(32)));
    HemicubeProbe half_probe(half);
    CHECK(half_probe(p, up).r == doctest::Approx(0.5 * unoccluded.r).epsilon(1e-12));
}

TEST_CASE("the offset: no self-shadowing on tessellated floors, no leaks at contact corners") {
    // A floor of 10 x 10 coplanar quads under a light: points on shared edges and vertices see
    // the whole light, exactly like interior points of the same polygon would.
    std::string floor = R"({"type": "mesh", "file": "grid_floor.obj", "material": "grey"})";
    const Scene s = load_scene_from_text(
        scene_json(floor + "," + light_json(Vec3(0, 2, 0), 1, 1), render_block(32)), "test.json",
        HCRT_TEST_DATA_DIR);
    HemicubeProbe probe(s);
    const int light = static_cast<int>(s.polygons.size()) - 1;
    for (double x : {-0.4, -0.2, 0.0, 0.2}) {
        for (double z : {-0.4, 0.0, 0.2, 0.3}) {
            const Vec3 p(x, 0.0, z);
            const double exact = lambert(s, light, p, Vec3(0, 1, 0));
            // Measured: within 1.9% (pixel-centre aliasing of the light's outline at n = 32);
            // the test asks 4%, relative. A point that saw its own floor would be far off.
            CHECK(std::abs(probe(p, Vec3(0, 1, 0)).r / exact - 1.0) < 0.04);
        }
    }
    // Two rooms sharing a wall at x = 0; the light is in room x > 0. A floor point in the dark
    // room 1e-9 from the wall receives nothing.
    const std::string rooms =
        polygon_json("grey", {{-2, 0, -2}, {-2, 0, 2}, {2, 0, 2}, {2, 0, -2}}) + "," +
        polygon_json("grey", {{0, 0, -2}, {0, 3, -2}, {0, 3, 2}, {0, 0, 2}}) + "," +
        polygon_json("grey", {{-2, 3, -2}, {2, 3, -2}, {2, 3, 2}, {-2, 3, 2}}) + "," +
        light_json(Vec3(1, 2.9, 0), 1, 1);
    const Scene r = scene_from_json(scene_json(rooms, render_block(64)));
    HemicubeProbe rooms_probe(r);
    CHECK(rooms_probe(Vec3(-1e-9, 0.0, 0.1), Vec3(0, 1, 0)) == Rgb(0.0));
    CHECK(rooms_probe(Vec3(-1e-9, 1.5, 0.1), Vec3(-1, 0, 0)) == Rgb(0.0));
    CHECK(rooms_probe(Vec3(1e-9, 0.0, 0.1), Vec3(0, 1, 0)).r > 0.01);
}
