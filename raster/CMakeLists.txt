# raster: the tile rasterizer that writes ID and depth buffers for item-buffer boxes,
# hemi-cube faces and frusta (visible_surface_processor.h), with its SIMD kernels behind
# simd.h and detail/. Includes only core.
add_library(hcrt_raster STATIC
  embree_vsp.cpp
  raster_scene.cpp
  rasterizer.cpp
  target.cpp
  view.cpp
)
target_link_libraries(hcrt_raster PUBLIC hcrt_core PRIVATE embree)
# Identical arithmetic on every code path: a vertex shared by two triangles must snap to the
# same fixed-point position however its triangles were processed.
target_compile_options(hcrt_raster PRIVATE -ffp-contract=off)
# Vectors are passed by value only between inline functions of one build.
target_compile_options(hcrt_raster PRIVATE -Wno-psabi)
