add_library(hcrt_render STATIC
  box_queue.cpp
  delta_form_factors.cpp
  emitters.cpp
  exact_direct_light.cpp
  hemicube.cpp
  integrator.cpp
  item_buffer_box.cpp
  light_directed.cpp
  radiosity.cpp
  memory_estimate.cpp
  reflection_frustum.cpp
  render_stats.cpp
  shading.cpp
)
target_link_libraries(hcrt_render PUBLIC hcrt_raster PRIVATE TBB::tbb PkgConfig::polyclipping)
