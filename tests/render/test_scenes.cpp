// Every scene in scenes/ loads and renders at a tiny resolution, and shows what it should.

#include <doctest/doctest.h>

#include <filesystem>
#include <set>

#include "core/scene/scene_loader.h"
#include "render/integrator.h"
#include "render/shading.h"

using namespace hcrt;
namespace fs = std::filesystem;

namespace {

const fs::path kScenes = fs::path(HCRT_SOURCE_DIR) / "scenes";

// Loads a scene at a tiny size and cheap settings.
Scene tiny(const std::string& name, int w = 40, int h = 30) {
    const std::vector<SceneOverride> o = {
        {"camera.resolution", "[" + std::to_string(w) + "," + std::to_string(h) + "]"},
        {"render.hemicube", "16"},
        {"render.adaptive_depth", "0"}};
    return load_scene(kScenes / name, o);
}

Image render(const Scene& s) {
    RenderOptions options;
    options.aovs = true;
    return render_image(s, options).image;
}

int object_named(const Scene& s, const std::string& name) {
    for (size_t i = 0; i < s.objects.size(); ++i) {
        if (s.objects[i].name == name) return static_cast<int>(i);
    }
    FAIL("no object named " << name);
    return -1;
}

// The diffuse light arriving at p with normal n, by hemi-cube, averaged over 16 turns (thin
// lights alias badly at n = 16).
double light_at(const Scene& s, const Vec3& p, const Vec3& n) {
    auto ctx = make_render_context(s, VspKind::raster);
    ThreadState ts;
    Rgb e(0.0);
    for (int k = 0; k < 16; ++k)
        e += gather_direct_light(*ctx, ts, p, n, 2.0 * kPi * k / 16.0) / 16.0;
    return e.r + e.g + e.b;
}

// Pixels whose centre sees a light are at least as bright as any other (ties: intensity
// clipping, and jittered samples near a light's outline).
void check_light_brightest(const Scene& s, const Image& img) {
    const int pid = img.channel_index("polygonID");
    float light = -1, other = -1;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            const float* p = img.at(x, y);
            const int polygon = static_cast<int>(p[pid]) - 1;
            const float v = p[0] + p[1] + p[2];
            if (polygon >= 0 && s.material_of(polygon).is_emitter()) {
                light = std::max(light, v);
            } else {
                other = std::max(other, v);
            }
        }
    }
    CHECK(light > 0.0f);
    CHECK(light >= other);
}

}  // namespace

TEST_CASE("every scene file loads, with lights and no warnings, and the gallery's are there") {
    std::set<std::string> found;
    for (const auto& entry : fs::directory_iterator(kScenes)) {
        if (entry.path().extension() != ".json") continue;
        CAPTURE(entry.path().string());
        const Scene s = load_scene(entry.path());
        CHECK(!s.emitters.empty());
        CHECK(s.warnings.empty());
        found.insert(entry.path().stem().string());
    }
    for (const char* name : {"cornell-box", "default", "plate2-large", "plate2-thin", "room",
                             "rock", "sierpinski-room"}) {
        CAPTURE(name);
        CHECK(found.count(name) == 1);
    }
}

TEST_CASE("plate 2: the occluder's shadow is darker than the lit floor, the light is brightest") {
    for (const char* name : {"plate2-thin.json", "plate2-large.json"}) {
        CAPTURE(name);
        Scene s = tiny(name, 32, 32);
        s.render.orientation_jitter = true;
        // The thin light is thinner than a pixel at this size.
        if (std::string(name) == "plate2-large.json") check_light_brightest(s, render(s));
        CHECK(light_at(s, Vec3(0, 0, 0), Vec3(0, 1, 0)) <
              0.2 * light_at(s, Vec3(1.2, 0, -1.2), Vec3(0, 1, 0)));
    }
}

TEST_CASE("room: the table shades the floor under it, the ceiling lights are brightest") {
    const Scene s = tiny("room.json");
    check_light_brightest(s, render(s));
    const double under = light_at(s, Vec3(0.0, 0.0, 0.6), Vec3(0, 1, 0));
    const double open = light_at(s, Vec3(2.0, 0.0, -2.0), Vec3(0, 1, 0));
    CHECK(under < 0.5 * open);
    object_named(s, "L-shaped rug (non-convex)");
}

TEST_CASE("Sierpinski room: level-4 pyramid, and the mirrors show the gold pyramid") {
    const Scene s = tiny("sierpinski-room.json", 48, 48);
    CHECK(s.objects.size() == 256 + 7);
    CHECK(s.render.hemicube == 16);
    const Image img = render(s);
    const int pid = img.channel_index("polygonID");
    // Mirror pixels have no diffuse light of their own: what they show is reflected; some of it
    // is the pyramid's gold (red well above blue), unlike the grey walls they face.
    int mirror = 0, gold = 0;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            const float* p = img.at(x, y);
            const int polygon = static_cast<int>(p[pid]) - 1;
            if (polygon < 0 || s.materials[s.polygons[polygon].material].name != "mirror") continue;
            ++mirror;
            gold += p[0] > 1.4f * p[2] + 0.02f;
        }
    }
    CHECK(mirror > 50);
    CHECK(gold > 5);
}

TEST_CASE("Cornell box: the tall block shadows the floor behind it, the light is brightest") {
    const Scene s = tiny("cornell-box.json", 32, 32);
    check_light_brightest(s, render(s));
    CHECK(light_at(s, Vec3(500, 0, 520), Vec3(0, 1, 0)) == 0.0);  // in the umbra of the tall block
    CHECK(light_at(s, Vec3(400, 0, 120), Vec3(0, 1, 0)) > 0.1);
}

TEST_CASE("default scene: the mirror sphere reflects the room") {
    const Scene s = tiny("default.json");
    const Image img = render(s);
    check_light_brightest(s, img);
    const int oid = img.channel_index("objectID");
    const int sphere = object_named(s, "mirror sphere");
    double sum = 0;
    int count = 0;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            if (img.at(x, y)[oid] == float(sphere + 1)) {
                sum += img.at(x, y)[0];
                ++count;
            }
        }
    }
    REQUIRE(count > 10);
    CHECK(sum / count > 0.05);  // a black mirror would show nothing
}
