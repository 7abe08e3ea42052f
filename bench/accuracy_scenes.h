#pragma once
// Six floor scenes of the plate-2 kind (Meyer 1990), for measuring the error of direct light
// at floor points against the exact integrator: polygonal lights and occluders over an 8 x 8
// floor at y = 0. Each names the floor region [x0, x1] x [z0, z1] its points cover: the
// shadows and the lit floor around them.

#include <cstdio>
#include <string>
#include <vector>

namespace hcrt::bench {

struct AccuracyScene {
    std::string name;
    std::string json;
    double x0, x1, z0, z1;
};

inline constexpr int kAccuracyScenes = 6;

namespace detail {

struct P {
    double x, y, z;
};

inline std::string polygon(const char* material, const std::vector<P>& v) {
    std::string s =
        std::string(R"({"type": "polygon", "material": ")") + material + R"(", "vertices": [)";
    for (size_t i = 0; i < v.size(); ++i) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "%s[%.9g, %.9g, %.9g]", i ? ", " : "", v[i].x, v[i].y,
                      v[i].z);
        s += buf;
    }
    return s + "]}";
}

// A w x d rectangle at height y centred on (x, z), facing down (a light) or up.
inline std::string rect(const char* material, double x, double y, double z, double w, double d) {
    return polygon(material, {{x - w / 2, y, z - d / 2},
                              {x + w / 2, y, z - d / 2},
                              {x + w / 2, y, z + d / 2},
                              {x - w / 2, y, z + d / 2}});
}

inline std::string scene(const std::string& objects) {
    return R"({"camera": {"eye": [0, 6, -6], "look_at": [0, 0, 0], "fov": 40, "resolution": [64, 64]},
      "render": {"hemicube": 32, "orientation_jitter": true},
      "materials": {"floor": {"diffuse": [0.7, 0.7, 0.7]}, "occluder": {"diffuse": [0.6, 0.2, 0.2]},
                    "light": {"emission": [10, 10, 10]}},
      "objects": [)" +
           polygon("floor", {{-4, 0, -4}, {-4, 0, 4}, {4, 0, 4}, {4, 0, -4}}) + ", " + objects +
           "]}";
}

}  // namespace detail

inline AccuracyScene accuracy_scene(int index) {
    using namespace detail;
    switch (index) {
        case 0:  // a thin 2 x 0.1 light over a square occluder
            return {
                "thin-light",
                scene(rect("light", 0, 2, 0, 2, 0.1) + ", " + rect("occluder", 0, 1, 0, 0.6, 0.6)),
                -2,
                2,
                -2,
                2};
        case 1:  // a large light and an L-shaped occluder
            return {"large-light-L-occluder",
                    scene(rect("light", 0, 3, 0, 2, 2) + ", " +
                          polygon("occluder", {{-0.6, 1, -0.6},
                                               {-0.6, 1, 0.6},
                                               {-0.2, 1, 0.6},
                                               {-0.2, 1, -0.2},
                                               {0.6, 1, -0.2},
                                               {0.6, 1, -0.6}})),
                    -2.5,
                    2.5,
                    -2.5,
                    2.5};
        case 2:  // a tilted occluder under a square light
            return {"tilted-occluder",
                    scene(rect("light", 0, 3, 0, 1, 1) + ", " +
                          polygon("occluder", {{-0.5, 0.8, -0.4},
                                               {0.5, 0.8, -0.4},
                                               {0.5, 1.6, 0.4},
                                               {-0.5, 1.6, 0.4}})),
                    -2,
                    2,
                    -2,
                    2};
        case 3:  // three occluders at three heights
            return {"three-occluders",
                    scene(rect("light", 0, 3, 0, 1.5, 1.5) + ", " +
                          rect("occluder", -0.7, 0.5, 0.3, 0.4, 0.4) + ", " +
                          rect("occluder", 0.5, 1.2, -0.4, 0.5, 0.3) + ", " +
                          rect("occluder", 0.1, 2.0, 0.6, 0.3, 0.6)),
                    -2,
                    2,
                    -2,
                    2};
        case 4:  // an L-shaped light over a square occluder
            return {"L-shaped-light",
                    scene(polygon("light", {{-1, 2.5, -1},
                                            {1, 2.5, -1},
                                            {1, 2.5, -0.5},
                                            {-0.5, 2.5, -0.5},
                                            {-0.5, 2.5, 1},
                                            {-1, 2.5, 1}}) +
                          ", " + rect("occluder", 0, 1, 0, 0.6, 0.6)),
                    -2,
                    2,
                    -2,
                    2};
        default:  // a small light high above: a sharp shadow
            return {"small-high-light",
                    scene(rect("light", 0, 6, 0, 0.2, 0.2) + ", " +
                          rect("occluder", 0.2, 1, 0.1, 0.8, 0.8)),
                    -1.5,
                    1.5,
                    -1.5,
                    1.5};
    }
}

}  // namespace hcrt::bench
