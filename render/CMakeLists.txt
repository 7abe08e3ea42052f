# render: the method on top of the rasterizer. Its folders, one library each, are the stages
# of docs/rendering.md; a folder includes only the layers below render and the folders before
# it in this order (scripts/check_layers.sh checks it):
#   direct/       delta form factors, hemi-cubes, light-directed windows and their shafts,
#                 the exact integrator, reflection frusta: eqs. (4) and (5)
#   indirect/     bounced light: the radiosity pre-pass and its final gather
#   output/       the box queue that hands out item-buffer boxes and streams their pixels
#   render/       (this folder) the integrator: sampling, shading, adaptive subdivision,
#                 threads, statistics, memory estimates
#   distributed/  renders over the ranks of an MPI job
add_subdirectory(direct)
add_subdirectory(indirect)
add_subdirectory(output)

add_library(hcrt_render STATIC
  integrator.cpp
  item_buffer_box.cpp
  memory_estimate.cpp
  render_stats.cpp
  shading.cpp
)
target_link_libraries(hcrt_render
  PUBLIC hcrt_render_direct hcrt_render_indirect hcrt_render_output
  PRIVATE TBB::tbb)

add_subdirectory(distributed)
