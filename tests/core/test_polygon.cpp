#include <doctest/doctest.h>

#include "core/polygon.h"

using namespace hcrt;

namespace {

double triangulated_area(const std::vector<Vec3>& v) {
    double sum = 0.0;
    for (const auto& t : triangulate_polygon(v)) {
        sum += 0.5 * glm::length(glm::cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]]));
    }
    return sum;
}

// Every triangle is wound like the polygon (its normal agrees with the polygon's).
bool windings_agree(const std::vector<Vec3>& v) {
    const Vec3 n = fit_plane(v).normal;
    for (const auto& t : triangulate_polygon(v)) {
        if (glm::dot(glm::cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]]), n) <= 0.0) return false;
    }
    return true;
}

}  // namespace

TEST_CASE("plane fit of a square gives its normal, area and zero deviation") {
    const std::vector<Vec3> sq = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}};
    const PlaneFit fit = fit_plane(sq);
    CHECK(fit.normal.z == doctest::Approx(1.0));
    CHECK(fit.area == doctest::Approx(6.0));
    CHECK(fit.max_deviation == doctest::Approx(0.0));
    CHECK_FALSE(validate_polygon(sq).has_value());
}

TEST_CASE("triangulation preserves area of convex and non-convex polygons") {
    SUBCASE("L shape") {
        const std::vector<Vec3> l = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                     {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
        CHECK(triangulate_polygon(l).size() == 4);
        CHECK(triangulated_area(l) == doctest::Approx(3.0));
        CHECK(windings_agree(l));
    }
    SUBCASE("comb with deep notches, tilted in 3-D") {
        // Seven teeth 1 wide and 4 high on a back 13 x 1, notches 1 wide between them: the
        // area is 13 + 7 * 4 = 41, and the tilt (y to 0.6 y along y and 0.8 y along z) keeps
        // lengths along y.
        std::vector<Vec3> comb;
        const int teeth = 7;
        for (int i = 0; i < teeth; ++i) {
            if (i > 0) comb.push_back({2.0 * i, -4, 0});
            comb.push_back({2.0 * i, 0, 0});
            comb.push_back({2.0 * i + 1, 0, 0});
            if (i + 1 < teeth) comb.push_back({2.0 * i + 1, -4, 0});
        }
        comb.push_back({2.0 * teeth - 1, -5, 0});
        comb.push_back({0, -5, 0});
        // Reverse into counter-clockwise order, then tilt.
        std::reverse(comb.begin(), comb.end());
        std::vector<Vec3> tilted;
        for (const Vec3& p : comb)
            tilted.push_back({p.x, p.y * 0.6, p.y * 0.8 + 10.0});
        REQUIRE(tilted.size() == 4 * teeth);
        CHECK(triangulated_area(tilted) == doctest::Approx(41.0).epsilon(1e-12).scale(0));
        CHECK(fit_plane(tilted).area == doctest::Approx(41.0).epsilon(1e-12).scale(0));
        CHECK(triangulate_polygon(tilted).size() == tilted.size() - 2);
        CHECK(windings_agree(tilted));
    }
    SUBCASE("collinear vertices leave no zero-area triangles") {
        const std::vector<Vec3> sq = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 2, 0},
                                      {1, 2, 0}, {0, 2, 0}, {0, 1, 0}};
        const auto tris = triangulate_polygon(sq);
        CHECK(triangulated_area(sq) == doctest::Approx(4.0));
        for (const auto& t : tris) {
            CHECK(glm::length(glm::cross(sq[t[1]] - sq[t[0]], sq[t[2]] - sq[t[0]])) > 1e-9);
        }
        CHECK(windings_agree(sq));
    }
    SUBCASE("clockwise polygon keeps its own winding") {
        const std::vector<Vec3> cw = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
        CHECK(fit_plane(cw).normal.z == doctest::Approx(-1.0));
        CHECK(windings_agree(cw));
        CHECK(triangulated_area(cw) == doctest::Approx(1.0));
    }
}

TEST_CASE("validation names what is wrong") {
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}})->find("at least 3") !=
          std::string::npos);
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}})->find("zero area") !=
          std::string::npos);
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0}})
              ->find("coincide") != std::string::npos);
    // Bow tie.
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {2, 2, 0}, {2, 0, 0}, {0, 1, 0}})
              ->find("intersects itself") != std::string::npos);
    // Cornell box red wall: fourth vertex 3.2 mm off the plane (docs/reference.md).
    const std::vector<Vec3> red = {
        {552.8, 0, 0}, {549.6, 0, 559.2}, {556, 548.8, 559.2}, {556, 548.8, 0}};
    const auto problem = validate_polygon(red);
    REQUIRE(problem.has_value());
    CHECK(problem->find("not planar") != std::string::npos);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {1, 0, nan}, {0, 1, 0}})
              ->find("not finite") != std::string::npos);
    // A spike that folds back along itself.
    CHECK(validate_polygon(std::vector<Vec3>{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}, {0, 1, 0}})
              .has_value());
}
