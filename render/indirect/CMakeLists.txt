# Bounced light: the radiosity pre-pass over patches, the irradiance cache's records, and the
# final gather that reads them. Includes direct/ and the layers below render.
add_library(hcrt_render_indirect STATIC
  irradiance_cache.cpp
  patch_grid.cpp
  radiosity.cpp
  row_partition.cpp
)
target_link_libraries(hcrt_render_indirect PUBLIC hcrt_render_direct PRIVATE TBB::tbb)
