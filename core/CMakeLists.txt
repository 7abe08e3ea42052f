add_library(hcrt_core STATIC
  bvh.cpp
  camera.cpp
  check.cpp
  error.cpp
  file_read.cpp
  form_factor.cpp
  image.cpp
  image_png.cpp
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
  PRIVATE tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF PNG::PNG ${CMAKE_DL_LIBS})

# OpenImageIO lives in a library of its own, loaded by image.cpp on first use: linking it
# into every program would make each one load its ~260 shared libraries at start-up.
add_library(hcrt_image_io MODULE image_io_oiio.cpp)
target_include_directories(hcrt_image_io PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hcrt_image_io PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(hcrt_image_io PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
# OpenEXR, likewise a module: it loads in about 5 ms, paid only by programs that read or write
# EXR.
add_library(hcrt_exr MODULE image_io_exr.cpp)
target_include_directories(hcrt_exr PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(hcrt_exr PRIVATE OpenEXR::OpenEXR)
set_target_properties(hcrt_exr PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(hcrt_core PRIVATE
  HCRT_IMAGE_IO_LIBRARY="$<TARGET_FILE:hcrt_image_io>"
  HCRT_EXR_LIBRARY="$<TARGET_FILE:hcrt_exr>")
add_dependencies(hcrt_core hcrt_image_io hcrt_exr)
