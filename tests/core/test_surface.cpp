#include <doctest/doctest.h>

#include "core/scene/ray_caster.h"
#include "core/scene/scene_loader.h"
#include "core/scene/surface.h"

using namespace hcrt;

namespace {

Scene curved_scene() {
    return load_scene_from_text(R"({
      "camera": {"eye": [0, 0, -10], "look_at": [0, 0, 0], "fov": 40},
      "materials": {"m": {"diffuse": [0.5, 0.5, 0.5]}},
      "objects": [
        {"type": "sphere", "material": "m", "center": [0, 0, 0], "radius": 2, "tessellation": 12,
         "transform": {"scale": [1, 1, 1]}},
        {"type": "cylinder", "material": "m", "base": [5, -1, 0], "top": [5, 1, 0], "radius": 1}
      ]})",
                                "curved.json", ".");
}

}  // namespace

TEST_CASE("sphere facets give exact hit points and normals") {
    const Scene s = curved_scene();
    const RayCaster caster(s);
    for (double x : {0.0, 0.3, -0.9, 1.4}) {
        Ray ray{Vec3(x, 0.2, -10), Vec3(0, 0, 1)};
        const auto hit = caster.closest_hit(ray, 0, kInfinity);
        REQUIRE(hit);
        SurfaceHit sh;
        REQUIRE(intersect_surface(s, static_cast<int>(hit->polygon), ray, &sh));
        // On the exact sphere, not on the facet.
        CHECK(glm::length(sh.position) == doctest::Approx(2.0).epsilon(1e-12));
        CHECK(glm::dot(sh.normal, glm::normalize(sh.position)) == doctest::Approx(1.0));
        CHECK(sh.t <= hit->t + 1e-12);  // the facet lies inside the sphere
        CHECK(sh.front);
    }
}

TEST_CASE("cylinder side and caps give exact hits") {
    const Scene s = curved_scene();
    const RayCaster caster(s);
    Ray side{Vec3(5.3, 0.1, -10), Vec3(0, 0, 1)};
    const auto hit = caster.closest_hit(side, 0, kInfinity);
    REQUIRE(hit);
    SurfaceHit sh;
    REQUIRE(intersect_surface(s, static_cast<int>(hit->polygon), side, &sh));
    const Vec3 radial(sh.position.x - 5.0, 0.0, sh.position.z);
    CHECK(glm::length(radial) == doctest::Approx(1.0));
    CHECK(glm::dot(sh.normal, glm::normalize(radial)) == doctest::Approx(1.0));

    Ray down{Vec3(5.2, 10, 0.1), Vec3(0, -1, 0)};
    const auto cap = caster.closest_hit(down, 0, kInfinity);
    REQUIRE(cap);
    REQUIRE(intersect_surface(s, static_cast<int>(cap->polygon), down, &sh));
    CHECK(sh.position.y == doctest::Approx(1.0));
    CHECK(sh.normal.y == doctest::Approx(1.0));
}
