#Bounced light : the radiosity pre - pass over patches and the final gather that reads it.
add_library(
    hcrt_render_indirect STATIC irradiance_cache.cpp patch_grid.cpp radiosity.cpp row_partition.cpp)
    target_link_libraries(hcrt_render_indirect PUBLIC hcrt_render_direct PRIVATE TBB::tbb)
