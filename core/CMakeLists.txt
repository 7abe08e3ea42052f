# core: the layer every other one stands on. Its root holds checks, errors, file reading,
# math, polygons, analytic form factors, the BVH and the camera; its folders, one library
# each, hold the mesh readers (mesh/), image I/O (image/) and the scene model with its
# loader and exact ray casting (scene/). Within core: root <- mesh, image <- scene.
add_library(hcrt_base STATIC
  bvh.cpp
  camera.cpp
  check.cpp
  error.cpp
  file_read.cpp
  form_factor.cpp
  polygon.cpp
)
target_include_directories(hcrt_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hcrt_base PUBLIC glm::glm)

add_subdirectory(mesh)
add_subdirectory(image)
add_subdirectory(scene)

# All of core, for the layers above.
add_library(hcrt_core INTERFACE)
target_link_libraries(hcrt_core INTERFACE hcrt_base hcrt_mesh hcrt_image hcrt_scene)
