# Mesh readers: OBJ/MTL, PLY, STL and glTF 2.0, each returning MeshData (mesh.h).
add_library(hcrt_mesh STATIC
  mesh.cpp
  mesh_gltf.cpp
  mesh_obj.cpp
  mesh_ply.cpp
  mesh_stl.cpp
)
target_link_libraries(hcrt_mesh
  PUBLIC hcrt_base
  PRIVATE tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
