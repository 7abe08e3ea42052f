# The scene model, its JSON loader (which reads the meshes a scene names), procedural
# solids, surfaces at hit points, and exact ray casting over the scene's BVH.
add_library(hcrt_scene STATIC
  json_reader.cpp
  procedural.cpp
  ray_caster.cpp
  scene.cpp
  scene_loader.cpp
  surface.cpp
)
target_link_libraries(hcrt_scene PUBLIC hcrt_base hcrt_mesh nlohmann_json::nlohmann_json)
