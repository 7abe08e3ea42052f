add_library(hcrt_core STATIC
  bvh.cpp
  camera.cpp
  check.cpp
  error.cpp
  file_read.cpp
  form_factor.cpp
  image.cpp
  json_reader.cpp
  mesh.cpp
  mesh_gltf.cpp
  mesh_obj.cpp
  mesh_ply.cpp
  mesh_stl.cpp
  polygon.cpp
  procedural.cpp
  ray_caster.cpp
  scene.cpp
  scene_loader.cpp
  surface.cpp
)
target_include_directories(hcrt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hcrt_core
  PUBLIC glm::glm nlohmann_json::nlohmann_json
  PRIVATE OpenImageIO::OpenImageIO tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
