#pragma once
// Loading scene files (JSON, documented in docs/scene-format.md) and OBJ/MTL meshes.
//
// Every problem with the input becomes one InputError naming the file and the place in it: a
// JSON path (`objects[3].vertices[2]`), a line of an OBJ file, or the `--set` option that
// caused it. Nothing is half-loaded: either a whole, checked Scene comes back or an error.

#include <filesystem>
#include <span>
#include <string>

#include "core/scene/scene.h"

namespace hcrt {

// `--set KEY=VALUE`: KEY is a dotted path into the scene file (`render.hemicube`,
// `camera.fov`), VALUE is JSON (a bare word is taken as a string).
struct SceneOverride {
    std::string key;
    std::string value;
    std::string origin = {};  // how messages name it; "--set KEY=VALUE" when empty
};

// Parses "KEY=VALUE"; throws InputError when there is no '='.
SceneOverride parse_override(const std::string& text);

Scene load_scene(const std::filesystem::path& file, std::span<const SceneOverride> overrides = {});

// The same from text in memory; relative mesh paths resolve against `base_folder`.
Scene load_scene_from_text(const std::string& text, const std::string& file_name,
                           const std::filesystem::path& base_folder,
                           std::span<const SceneOverride> overrides = {});

// The keys of a scene's `render` block, in the order the loader reads them.
std::span<const std::string_view> render_keys();

// Limits the loader enforces, for messages and tests.
inline constexpr int kMaxImageSide = 16384;

}  // namespace hcrt
