include(doctest)

# One test program per layer; each doctest case is its own CTest test.
function(hcrt_add_test_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} main.cpp ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE doctest::doctest ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    HCRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HCRT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  if(HCRT_SANITIZE)
    # Leaks of third-party libraries at exit (tests/lsan.supp) are not hcrt's.
    doctest_discover_tests(${name} TEST_PREFIX "${name}: "
      PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  else()
    doctest_discover_tests(${name} TEST_PREFIX "${name}: ")
  endif()
endfunction()

hcrt_add_test_program(test_core
  SOURCES
    core/test_bvh.cpp
    core/test_image.cpp
    core/test_mesh.cpp
    core/test_polygon.cpp
    core/test_random.cpp
    core/test_scene_loader.cpp
    core/test_surface.cpp
  LIBS hcrt_core ZLIB::ZLIB)

hcrt_add_test_program(test_raster
  SOURCES
    raster/test_hemicube_raster.cpp
    raster/test_rasterizer.cpp
  LIBS hcrt_raster TBB::tbb)
# The snapping regression test reaches into raster/detail: same flags as the library.
target_compile_options(test_raster PRIVATE -ffp-contract=off -Wno-psabi)

hcrt_add_test_program(test_render
  SOURCES
    render/test_box_queue.cpp
    render/test_checkpoint.cpp
    render/test_delta_form_factors.cpp
    render/test_exact_direct_light.cpp
    render/test_hemicube.cpp
    render/test_integrator.cpp
    render/test_irradiance_cache.cpp
    render/test_light_directed.cpp
    render/test_radiosity.cpp
    render/test_reflection_frustum.cpp
    render/test_scenes.cpp
    render/test_shaft_cache.cpp
  LIBS hcrt_render TBB::tbb)

hcrt_add_test_program(test_apps SOURCES apps/test_cli.cpp)
target_compile_definitions(test_apps PRIVATE HCRT_BINARY="$<TARGET_FILE:hcrt>")
add_dependencies(test_apps hcrt)

# Renders spread over an MPI job: where libhcrt_mpi.so is built and mpirun is installed (with
# HCRT_MPI=ON, as scripts/test.sh builds, both must be).
find_program(HCRT_MPIRUN mpirun)
if(HCRT_MPI STREQUAL "ON" AND NOT (TARGET hcrt_mpi AND HCRT_MPIRUN))
  message(FATAL_ERROR "HCRT_MPI is ON, but mpirun was not found: install openmpi-bin")
endif()
if(TARGET hcrt_mpi AND HCRT_MPIRUN)
  set(_mpi_test "mpi: 2 ranks give one process's bytes; bad input, a killed rank and an interrupt end cleanly")
  add_test(NAME "${_mpi_test}"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_mpi.sh $<TARGET_FILE:hcrt>
            ${PROJECT_SOURCE_DIR}/scenes)
  # mpirun binds its ranks to cores: alone, so that no other test shares them. Open MPI's
  # allocations at exit are not hcrt's leaks.
  set_tests_properties("${_mpi_test}" PROPERTIES RUN_SERIAL TRUE
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()

# The rasterizer's probe checksums (CONTRIBUTING.md): where the benchmarks are built.
if(HCRT_BUILD_BENCH)
  add_test(NAME "raster: the probe checksums are the recorded ones"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/raster/probe_checksums.sh $<TARGET_FILE:raster_probe>)
endif()

# The layering rule (CONTRIBUTING.md): no include points up a layer or across folders.
add_test(NAME "layers: no include points up a layer"
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layers.sh ${PROJECT_SOURCE_DIR})

# The docs: links and anchors resolve, no history, every render key documented.
add_test(NAME "docs: links resolve, no history, every render key documented"
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_docs.sh ${PROJECT_SOURCE_DIR})
