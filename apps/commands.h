#pragma once
// The subcommands of hcrt. Each returns the exit status; bad input is thrown as InputError.

#include <string>
#include <vector>

#include "core/scene/scene_loader.h"

namespace hcrt::app {

// hcrt's exit statuses: 0 done, 1 failed (or interrupted), 2 bad input.
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

struct RenderArgs {
    std::string scene;
    std::string output;
    std::string resolution;
    // Numbers whose range the scene checks are kept as typed, so that a message can repeat
    // them; empty: as the scene says.
    std::string hemicube;
    std::string seed;
    int threads = 0;  // 0: all hardware threads
    std::vector<std::string> sets;
    std::vector<int> crop;  // empty, or x0, y0, x1, y1
    std::string vsp = "raster";
    std::string integrator;  // empty: as the scene says
    std::string scanline;
    bool aovs = false;
    bool checkpoint = false;  // keep finished boxes in OUTPUT.checkpoint, resume from it
    bool quiet = false;
};

struct InfoArgs {
    std::string scene;
    std::string resolution;         // WIDTHxHEIGHT, empty: the scene's
    std::vector<std::string> sets;  // --set KEY=VALUE overrides, as for render
    bool aovs = false;              // the memory of a render with --aov
};

struct CompareArgs {
    std::string a, b;
    std::string mask;       // an object index as typed; empty: every pixel
    bool interior = false;  // only pixels inside one polygon, not lights (compare_images)
    std::string error_image;
    bool csv = false;
};

struct Plate2Args {
    std::string scenes = "scenes";
    std::string output = "out/plate2";
    std::string resolution;
    int threads = 0;
    bool quiet = false;
};

int run_render(const RenderArgs& args);
// --resolution WIDTHxHEIGHT as a scene override (render and plate2); throws InputError.
SceneOverride resolution_override(const std::string& text);
// Prints a loaded scene's warnings to stderr, one "hcrt: ..." line each.
void print_warnings(const std::vector<std::string>& warnings);
int run_plate2(const Plate2Args& args);
int run_info(const InfoArgs& args);
int run_compare(const CompareArgs& args);

}  // namespace hcrt::app
