add_executable(bench_raster bench_main.cpp bench_raster.cpp)
target_link_libraries(bench_raster PRIVATE hcrt_raster benchmark::benchmark)

add_executable(bench_integrator bench_integrator.cpp)
target_link_libraries(bench_integrator PRIVATE hcrt_render benchmark::benchmark)
target_compile_definitions(bench_integrator PRIVATE HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A fixed workload for profiling and instruction counts (bench/icount.sh).
add_executable(raster_probe raster_probe.cpp)
target_link_libraries(raster_probe PRIVATE hcrt_raster)
