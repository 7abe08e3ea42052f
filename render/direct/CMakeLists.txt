# Direct light: delta form factors, hemi-cubes, light-directed windows and their shafts, the
# exact integrator, reflection frusta.
add_library(hcrt_render_direct STATIC
  delta_form_factors.cpp
  emitters.cpp
  exact_direct_light.cpp
  hemicube.cpp
  light_directed.cpp
  reflection_frustum.cpp
  shaft_cache.cpp
)
target_link_libraries(hcrt_render_direct PUBLIC hcrt_raster PRIVATE TBB::tbb PkgConfig::polyclipping)
