add_executable(bench_raster bench_main.cpp bench_raster.cpp)
target_link_libraries(bench_raster PRIVATE hcrt_raster benchmark::benchmark)

add_executable(raster_probe raster_probe.cpp)
target_link_libraries(raster_probe PRIVATE hcrt_raster)
