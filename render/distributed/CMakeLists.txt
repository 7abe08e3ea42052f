# Renders spread over an MPI job: the MPI code is a plugin that hcrt loads only under mpirun
# (mpi_plugin.h), so that MPI costs a plain render nothing.
# HCRT_MPI: AUTO (default) builds it where MPI is found; ON requires it; OFF leaves it out.
add_library(hcrt_render_distributed STATIC distributed.cpp)
target_link_libraries(hcrt_render_distributed PUBLIC hcrt_render PRIVATE ${CMAKE_DL_LIBS})

set(HCRT_MPI "AUTO" CACHE STRING "Build libhcrt_mpi.so, for mpirun -np K hcrt render: AUTO, ON, OFF")
if(HCRT_MPI)
  enable_language(C)
  find_package(MPI COMPONENTS C)
  if(HCRT_MPI STREQUAL "AUTO")
    set(_hcrt_mpi ${MPI_C_FOUND})
  elseif(NOT MPI_C_FOUND)
    message(FATAL_ERROR "HCRT_MPI is ON, but no MPI was found: install libopenmpi-dev")
  else()
    set(_hcrt_mpi ON)
  endif()
endif()
if(_hcrt_mpi)
  add_library(hcrt_mpi MODULE mpi_plugin.cpp)
  target_include_directories(hcrt_mpi PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(hcrt_mpi PRIVATE MPI::MPI_C)
  # The C API only: no MPI-2 C++ bindings (libmpi_cxx).
  target_compile_definitions(hcrt_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  set_target_properties(hcrt_mpi PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_compile_definitions(hcrt_render_distributed PRIVATE
    HCRT_MPI_LIBRARY="$<TARGET_FILE:hcrt_mpi>")
  add_dependencies(hcrt_render_distributed hcrt_mpi)
endif()
