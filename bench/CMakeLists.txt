add_executable(bench_raster bench_main.cpp bench_raster.cpp)
target_link_libraries(bench_raster PRIVATE hcrt_raster benchmark::benchmark)

add_executable(bench_integrator bench_integrator.cpp)
target_link_libraries(bench_integrator PRIVATE hcrt_render benchmark::benchmark)
target_compile_definitions(bench_integrator PRIVATE HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A fixed workload for profiling and instruction counts (bench/icount.sh).
add_executable(raster_probe raster_probe.cpp)
target_link_libraries(raster_probe PRIVATE hcrt_raster)

# Mesh readers, against assimp when it is installed (libassimp-dev; not a dependency: the
# comparison that chose the readers, see docs/benchmarks.md).
add_executable(bench_mesh_load bench_mesh_load.cpp)
target_link_libraries(bench_mesh_load PRIVATE hcrt_core benchmark::benchmark)
target_compile_definitions(bench_mesh_load PRIVATE HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
find_package(assimp QUIET)
if(assimp_FOUND)
  target_link_libraries(bench_mesh_load PRIVATE assimp::assimp)
  target_compile_definitions(bench_mesh_load PRIVATE HCRT_HAVE_ASSIMP)
endif()

# The image libraries' loads alone, for bench/startup.py.
add_executable(load_image_io load_image_io.cpp)
target_link_libraries(load_image_io PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(load_image_io PRIVATE
  HCRT_IMAGE_IO_LIBRARY="$<TARGET_FILE:hcrt_image_io>"
  HCRT_EXR_LIBRARY="$<TARGET_FILE:hcrt_exr>"
  HCRT_TIFF_JPEG_LIBRARY="$<TARGET_FILE:hcrt_tiff_jpeg>")
add_dependencies(load_image_io hcrt_image_io hcrt_exr hcrt_tiff_jpeg)

# Light-directed hemi-cubes: error and cost against the full hemi-cube and the exact integrator.
add_executable(bench_light_directed bench_light_directed.cpp)
target_link_libraries(bench_light_directed PRIVATE hcrt_render benchmark::benchmark)
target_compile_definitions(bench_light_directed PRIVATE HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A box's render against what the writing process pays for it: the scale model's inputs.
add_executable(bench_stream bench_stream.cpp)
target_link_libraries(bench_stream PRIVATE hcrt_render benchmark::benchmark)
target_compile_definitions(bench_stream PRIVATE HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
