// The exact integrator (issue 5) against closed forms, and the hemi-cube converging to it.
// Where polygon booleans are involved, agreement is to about 1e-11 relative (Clipper computes on
// a grid of 1e-12 of the emitter's size); where they are not, to rounding.

#include <doctest/doctest.h>

#include "core/form_factor.h"
#include "core/random.h"
#include "core/scene/ray_caster.h"
#include "render/direct/delta_form_factors.h"
#include "render/direct/exact_direct_light.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// An axis-aligned rectangle [x0, x1] x [z0, z1] at height y, facing down (-y).
std::string rect_json(const std::string& material, double x0, double x1, double z0, double z1,
                      double y) {
    return polygon_json(material, {{x0, y, z0}, {x1, y, z0}, {x1, y, z1}, {x0, y, z1}});
}

// Form factor from the origin (normal +y) of the rectangle [x0, x1] x [z0, z1] at height h,
// by Lambert's formula.
double rect_ff(double x0, double x1, double z0, double z1, double h) {
    if (!(x1 > x0 && z1 > z0)) return 0.0;
    const std::vector<Vec3> r = {{x0, h, z0}, {x1, h, z0}, {x1, h, z1}, {x0, h, z1}};
    return std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 1, 0), r));
}

}  // namespace

TEST_CASE("Lambert's contour integral agrees with the closed form of a rectangle") {
    // polygon_form_factor() takes each edge's angle from its own arc tangent; the hemi-cube's
    // rectangle_form_factor() is a closed form in std::atan. Rectangles on the plane z = 1 over
    // a receiver at the origin facing +z: tiny, ordinary, and reaching towards the horizon.
    Rng rng(41);
    double worst = 0.0;
    for (int i = 0; i < 3000; ++i) {
        const double scale = std::pow(10.0, rng.uniform(-2.0, 3.0));
        const double ac = rng.uniform(-1.0, 0.5) * scale;
        const double bc = rng.uniform(-1.0, 0.5) * scale;
        const double a0 = ac, a1 = ac + scale * rng.uniform(0.1, 1.0);
        const double b0 = bc, b1 = bc + scale * rng.uniform(0.1, 1.0);
        const std::vector<Vec3> r = {{a0, b0, 1}, {a1, b0, 1}, {a1, b1, 1}, {a0, b1, 1}};
        const double contour = std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), r));
        const double closed = rectangle_form_factor(true, a0, a1, b0, b1);
        worst = std::max(worst, std::abs(contour - closed) / closed);
    }
    // (Both lose digits on small or far rectangles: 8.5e-10 at worst here, whichever arc
    // tangent the contour takes.)
    CHECK(worst < 1e-8);
}

TEST_CASE("angle_from() is atan2 for y > 0, to a few ulp") {
    Rng rng(43);
    double worst = 0.0;
    for (int i = 0; i < 200000; ++i) {
        const double y = std::abs(rng.uniform(-1.0, 1.0)) * std::pow(10.0, rng.uniform(-12.0, 3.0));
        const double x = rng.uniform(-1.0, 1.0) * std::pow(10.0, rng.uniform(-12.0, 3.0));
        if (!(y > 0.0)) continue;
        const double want = std::atan2(y, x);
        const double ulp = std::nextafter(want, INFINITY) - want;
        worst = std::max(worst, std::abs(angle_from(y, x) - want) / ulp);
    }
    CHECK(worst <= 3.0);
    CHECK(angle_from(1.0, 1.0) == doctest::Approx(kPi / 4).epsilon(1e-16));
    CHECK(angle_from(1.0, 0.0) == doctest::Approx(kPi / 2).epsilon(1e-16));
    CHECK(angle_from(1e-300, -1.0) == doctest::Approx(kPi).epsilon(1e-16));
    CHECK(angle_from(1e-300, 1.0) == 1e-300);
}

namespace {

struct Exact {
    explicit Exact(const std::string& objects)
        : scene(scene_from_json(scene_json(objects))), light(scene) {}
    double operator()(const Vec3& p = Vec3(0.0), const Vec3& n = Vec3(0, 1, 0)) const {
        return light.visible_form_factor(0, p, n);
    }
    Scene scene;
    ExactDirectLight light;
};

}  // namespace

TEST_CASE("unoccluded rectangles match the closed form to 1e-9") {
    // docs/reference.md: a 1 x 1 square at height 2 centred above p: F = 0.0734776; a 2 x 2 square
    // at height 1: 0.5541264240.
    CHECK(std::abs(Exact(rect_json("lamp", -0.5, 0.5, -0.5, 0.5, 2.0))() -
                   4.0 * corner_rectangle_form_factor(0.5, 0.5, 2.0)) < 1e-9);
    CHECK(4.0 * corner_rectangle_form_factor(0.5, 0.5, 2.0) ==
          doctest::Approx(0.0734776).epsilon(1e-6).scale(0));
    CHECK(std::abs(Exact(rect_json("lamp", -1, 1, -1, 1, 1.0))() - 0.5541264240) < 1e-9);
    // Corner above p: the closed form with X = a/h, Y = b/h.
    for (double h : {0.5, 1.0, 3.0}) {
        for (auto [a, b] : {std::pair{1.0, 2.0}, std::pair{0.3, 0.7}, std::pair{4.0, 0.2}}) {
            CHECK(std::abs(Exact(rect_json("lamp", 0, a, 0, b, h))() -
                           corner_rectangle_form_factor(a, b, h)) < 1e-9);
        }
    }
}

TEST_CASE("umbra is exactly 0, a half-covered symmetric light exactly half") {
    const std::string light = rect_json("lamp", -0.5, 0.5, -0.5, 0.5, 2.0);
    CHECK(Exact(light + "," + rect_json("black", -2, 2, -2, 2, 1.0))() == 0.0);
    const double full = Exact(light)();
    CHECK(Exact(light + "," + rect_json("black", -3, 0, -3, 3, 1.0))() ==
          doctest::Approx(0.5 * full).epsilon(1e-11));
    // Seen from its back a one-sided light gives nothing; a two-sided one the same as its front.
    const Exact back(rect_json("lamp", -0.5, 0.5, -0.5, 0.5, -2.0));
    CHECK(back.light.irradiance(Vec3(0.0), Vec3(0, -1, 0)) == Rgb(0.0));
    const Exact both(polygon_json(
        "lamp2", {{-0.5, -2, -0.5}, {0.5, -2, -0.5}, {0.5, -2, 0.5}, {-0.5, -2, 0.5}}));
    CHECK(both.light.irradiance(Vec3(0.0), Vec3(0, -1, 0)).r ==
          doctest::Approx(2.0 * full).epsilon(1e-12));
}

TEST_CASE("an emitter partly below the horizon") {
    // A vertical light crossing p's tangent plane: only its upper part counts.
    const Exact e(
        polygon_json("lamp", {{-0.5, -1, 2}, {0.5, -1, 2}, {0.5, 1.5, 2}, {-0.5, 1.5, 2}}));
    const std::vector<Vec3> upper = {{-0.5, 0, 2}, {0.5, 0, 2}, {0.5, 1.5, 2}, {-0.5, 1.5, 2}};
    CHECK(e() == doctest::Approx(std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 1, 0), upper)))
                     .epsilon(1e-11));
    // Tilted receiver normals: against Lambert's formula on the clipped polygon.
    Rng rng(2);
    for (int i = 0; i < 20; ++i) {
        Vec3 n;
        for (int k = 0; k < 3; ++k)
            n[k] = rng.uniform(-1, 1);
        n = glm::normalize(n);
        const std::vector<Vec3> full = {{-0.5, -1, 2}, {0.5, -1, 2}, {0.5, 1.5, 2}, {-0.5, 1.5, 2}};
        const double expected = std::abs(
            polygon_form_factor(Vec3(0.0), n, clip_polygon_to_halfspace(full, Vec3(0.0), n)));
        // The light faces -z: p (at z = 0) sees its front only when the light's normal is -z;
        // this polygon is wound to face -z.
        CHECK(e(Vec3(0.0), n) == doctest::Approx(expected).epsilon(1e-11));
    }
}

TEST_CASE("a non-convex emitter, a non-convex occluder, overlapping occluders") {
    const double h = 2.0;
    // An L-shaped light: the 2 x 2 square minus its quadrant x > 0, z > 0.
    const Exact l(polygon_json(
        "lamp", {{-1, h, -1}, {1, h, -1}, {1, h, 0}, {0, h, 0}, {0, h, 1}, {-1, h, 1}}));
    CHECK(l() == doctest::Approx(rect_ff(-1, 1, -1, 1, h) - rect_ff(0, 1, 0, 1, h)).epsilon(1e-12));

    // Occluders at height 1 cast shadows scaled by h / 1 = 2 about p's foot on the light plane.
    const std::string light = rect_json("lamp", -1, 1, -1, 1, h);
    // A non-convex (L-shaped) occluder: [0, 0.25] x [-0.25, 0.25] plus [-0.25, 0] x [0, 0.25].
    const Exact lo(light + "," +
                   polygon_json("black", {{0, 1, -0.25},
                                          {0.25, 1, -0.25},
                                          {0.25, 1, 0.25},
                                          {-0.25, 1, 0.25},
                                          {-0.25, 1, 0},
                                          {0, 1, 0}}));
    const double shadow = rect_ff(0, 0.5, -0.5, 0.5, h) + rect_ff(-0.5, 0, 0, 0.5, h);
    CHECK(lo() == doctest::Approx(rect_ff(-1, 1, -1, 1, h) - shadow).epsilon(1e-11));
    // Two overlapping occluders: inclusion and exclusion.
    const Exact two(light + "," + rect_json("black", -0.4, 0.1, -0.3, 0.2, 1.0) + "," +
                    rect_json("black", -0.1, 0.3, -0.1, 0.4, 1.0));
    const double s1 = rect_ff(-0.8, 0.2, -0.6, 0.4, h), s2 = rect_ff(-0.2, 0.6, -0.2, 0.8, h),
                 s12 = rect_ff(-0.2, 0.2, -0.2, 0.4, h);
    CHECK(two() == doctest::Approx(rect_ff(-1, 1, -1, 1, h) - (s1 + s2 - s12)).epsilon(1e-11));
    // Three occluders, one hidden behind another: the same as two.
    const Exact three(light + "," + rect_json("black", -0.4, 0.1, -0.3, 0.2, 1.0) + "," +
                      rect_json("black", -0.1, 0.3, -0.1, 0.4, 1.0) + "," +
                      rect_json("black", -0.3, 0.0, -0.2, 0.1, 1.5));
    CHECK(three() == doctest::Approx(two()).epsilon(1e-11));
}

TEST_CASE("occluders crossing p's tangent plane or the emitter's plane") {
    const std::string light = rect_json("lamp", -1, 1, -1, 1, 2.0);
    // A wall x = 0.3 from below p to above the light: a ray to light point (x, 2, z) crosses it
    // at height 0.6 / x, inside the wall, whenever x > 0.3.
    const Exact wall(
        light + "," +
        polygon_json("black", {{0.3, -1, -3}, {0.3, 3, -3}, {0.3, 3, 3}, {0.3, -1, 3}}));
    CHECK(wall() == doctest::Approx(rect_ff(-1, 0.3, -1, 1, 2.0)).epsilon(1e-11));
    // A sloping occluder from under the floor up through the light's plane, beside p: only its
    // part between p and the light's plane counts, and all of that is in view.
    const Exact slope(
        light + "," +
        polygon_json("black", {{0.5, -1, -3}, {0.5, -1, 3}, {1.5, 3, 3}, {1.5, 3, -3}}));
    // The slope x = 0.75 + 0.25 y: the ray to light point (x, 2, z) meets it at parameter
    // t = 0.75 / (x - 0.5), inside (0, 1) only for x > 1.25: nothing of the light is hidden.
    CHECK(slope() == doctest::Approx(rect_ff(-1, 1, -1, 1, 2.0)).epsilon(1e-11));
    const Exact slope2(
        light + "," +
        polygon_json("black", {{-0.5, -1, -3}, {-0.5, -1, 3}, {0.5, 3, 3}, {0.5, 3, -3}}));
    // x = -0.25 + 0.25 y: met at t = 0.25 / (0.5 - x), inside (0, 1) for x < 0.25: hidden.
    // (Regression: the two shadows of this quad share a nearly collinear edge along the
    // light's own edges; Boost.Geometry 1.74's overlays returned a wrong area here.)
    CHECK(slope2() == doctest::Approx(rect_ff(0.25, 1, -1, 1, 2.0)).epsilon(1e-11));
}

TEST_CASE("the hemi-cube converges to the exact value") {
    // A light and an occluder over a floor: points in the open and in the penumbra. With exact
    // delta form factors and orientation jitter averaged (32 turns), the mean relative error
    // falls with n; at n = 256 it is below 1% (docs/reference.md: errors of this light's size are
    // about 1e-3 at n = 32 when aligned, falling as 1/n^2; random turns fall as about 1/n).
    const std::string objects = rect_json("lamp", -0.5, 0.5, -0.5, 0.5, 2.0) + "," +
                                rect_json("black", 0.1, 1.5, -1, 1, 1.0);
    const std::vector<Vec3> points = {
        {-0.6, 0, 0.1}, {0.0, 0, 0.0}, {0.05, 0, -0.1}, {0.15, 0, 0.2}, {-0.3, 0, -0.4}};
    const Scene exact_scene = scene_from_json(scene_json(objects));
    const ExactDirectLight exact(exact_scene);
    double previous = 1.0;
    for (int n : {16, 32, 64, 128, 256}) {
        const Scene s = scene_from_json(scene_json(
            objects, R"({"light_directed": false, "hemicube": )" + std::to_string(n) + "}"));
        HemicubeProbe probe(s);
        Rng rng(11);
        double error = 0.0;
        for (const Vec3& p : points) {
            const double truth =
                exact.irradiance(p + probe.ctx->hemicube.offset * Vec3(0, 1, 0), Vec3(0, 1, 0)).r;
            REQUIRE(truth > 0.005);
            double mean = 0.0;
            for (int k = 0; k < 32; ++k)
                mean += probe(p, Vec3(0, 1, 0), rng.uniform(0, 2 * kPi)).r / 32.0;
            error += std::abs(mean / truth - 1.0) / double(points.size());
        }
        MESSAGE("n = ", n, ": mean relative error ", error);
        CHECK(error < previous);
        previous = error;
        if (n == 256) CHECK(error < 0.01);
    }
}

TEST_CASE("random occluder clouds agree with Monte Carlo ray casting") {
    // Stratified Monte Carlo over the light with exact ray casts: the exact value must lie
    // within the estimate's error (about 0.5% here) in every configuration.
    Rng rng(21);
    for (int trial = 0; trial < 12; ++trial) {
        std::string objects = rect_json("lamp", -1, 1, -0.6, 0.6, 2.0);
        for (int k = 0; k < 6; ++k) {
            const double x = rng.uniform(-1.2, 1.2), z = rng.uniform(-1.2, 1.2),
                         y = rng.uniform(0.3, 1.8);
            const double a = rng.uniform(0.1, 0.6), b = rng.uniform(0.1, 0.6),
                         tilt = rng.uniform(-0.3, 0.3);
            objects +=
                "," +
                polygon_json(
                    "black",
                    {{x, y, z}, {x + a, y + tilt, z}, {x + a, y + tilt, z + b}, {x, y, z + b}});
        }
        const Scene s = scene_from_json(scene_json(objects));
        const ExactDirectLight exact(s);
        const RayCaster caster(s);
        const Vec3 p(rng.uniform(-0.5, 0.5), 0.0, rng.uniform(-0.5, 0.5));
        // F = integral over the light of cos cos' / (pi r^2) dA, estimated on a jittered grid.
        const int m = 200;
        double f = 0.0;
        for (int j = 0; j < m; ++j) {
            for (int i = 0; i < m; ++i) {
                const Vec3 q(-1 + 2 * (i + rng.uniform()) / m, 2.0,
                             -0.6 + 1.2 * (j + rng.uniform()) / m);
                const Vec3 d = q - p;
                const double r2 = glm::dot(d, d);
                if (caster.any_hit(Ray{p, d}, 1e-9, 1.0 - 1e-9)) continue;
                f += (d.y / std::sqrt(r2)) * (d.y / std::sqrt(r2)) / (kPi * r2) *
                     (2.0 * 1.2 / (m * m));
            }
        }
        CAPTURE(trial);
        CHECK(exact.visible_form_factor(0, p, Vec3(0, 1, 0)) ==
              doctest::Approx(f).epsilon(0.01).scale(0.002));
        CHECK(exact.failures() == 0);
    }
}

TEST_CASE("a light set into a coplanar ceiling is not hidden by it, whatever the rounding") {
    // A lamp lying inside a larger ceiling polygon of the same plane, both tilted, so that the
    // plane's offset and each vertex's distance to it round differently from point to point.
    // The ceiling lies in the lamp's plane to rounding: it hides none of the lamp, and the
    // exact term is the lamp's whole form factor (Lambert's formula, to 1e-12). A refactor that
    // moved the plane's offset by one ulp (-2.0000000000000004 for -2) once made the ceiling's
    // vertices lie 4e-16 in front of it, and the ceiling hid the lamp at every one of these
    // points.
    const double ca = std::cos(0.3), sa = std::sin(0.3), cb = std::cos(0.2), sb = std::sin(0.2);
    const Mat3 turn = Mat3(Vec3(1, 0, 0), Vec3(0, ca, sa), Vec3(0, -sa, ca)) *
                      Mat3(Vec3(cb, sb, 0), Vec3(-sb, cb, 0), Vec3(0, 0, 1));
    auto at = [&](double x, double y, double z) { return turn * Vec3(x, y, z); };
    const std::vector<Vec3> lamp = {at(3, 2, -0.5), at(4, 2, -0.5), at(4, 2, 0.5), at(3, 2, 0.5)};
    const Scene s = scene_from_json(
        scene_json(polygon_json("lamp", {lamp[0], lamp[1], lamp[2], lamp[3]}) + ", " +
                   polygon_json("grey", {at(2, 2, -2), at(6, 2, -2), at(6, 2, 2), at(2, 2, 2)})));
    const ExactDirectLight exact(s);
    Rng rng(11);
    int checked = 0;
    for (int i = 0; i < 200; ++i) {
        const Vec3 p = at(rng.uniform(-1, 1), 2.0 - rng.uniform(1e-4, 1.0), rng.uniform(-0.5, 0.5));
        const Vec3 n = turn * Vec3(1, 0, 0);
        const double whole = std::abs(polygon_form_factor(p, n, lamp));
        if (!(whole > 0.0)) continue;
        ++checked;
        CHECK(exact.visible_form_factor(0, p, n) == doctest::Approx(whole).epsilon(1e-12).scale(0));
    }
    CHECK(checked > 150);
}
