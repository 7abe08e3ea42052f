# libFuzzer targets (HCRT_FUZZ=ON, clang): the scene loader, each mesh reader, the PNG reader
# and the EXR reader, with ASan and UBSan. Seed corpora come from the shipped scenes, the test files and
# the docs' images (run_fuzzers.sh).
set(_targets scene obj ply stl gltf png exr)
list(LENGTH _targets _count)
math(EXPR _last "${_count} - 1")
foreach(i RANGE ${_last})
  list(GET _targets ${i} name)
  add_executable(fuzz_${name} fuzz_targets.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE HCRT_FUZZ_TARGET=${i})
  target_link_libraries(fuzz_${name} PRIVATE hcrt_core)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

# The EXR target's seeds, written by hcrt's own EXR writer (no EXR file is shipped).
add_executable(exr_seeds exr_seeds.cpp)
target_link_libraries(exr_seeds PRIVATE hcrt_core)
