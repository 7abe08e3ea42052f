cmake_minimum_required(VERSION 3.25)
project(hcrt VERSION 0.1.0 LANGUAGES CXX)

# Layers: core <- raster <- render <- apps; bench and tests sit on top.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# HCRT_ARCH selects the instruction set the whole build targets:
#   native (default)  the host CPU's SIMD (AVX-512 or AVX2 where present)
#   x86-64-v3         AVX2 + FMA, runs on Haswell and later
#   x86-64            any x86-64 CPU (SSE2); the rasterizer falls back to narrow SIMD
set(HCRT_ARCH "native" CACHE STRING "-march value for every target (native, x86-64-v3, x86-64, ...)")
option(HCRT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HCRT_BUILD_TESTS "Build the doctest suite" ON)
option(HCRT_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HCRT_FUZZ "Build only core and the libFuzzer targets (clang; ASan and UBSan)" OFF)

add_compile_options(-Wall -Wextra -march=${HCRT_ARCH})
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 warns falsely on `"text" + std::string` (GCC bug 105651).
  add_compile_options(-Wno-restrict)
endif()
if(HCRT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HCRT_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HCRT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(PNG REQUIRED)
find_package(OpenEXR 3 REQUIRED)
find_package(TIFF 4.5 REQUIRED)
find_package(JPEG REQUIRED)
# Debian 12's OpenImageIO config names /usr/include/opencv4 as an include folder although
# libopenimageio-dev does not depend on OpenCV; drop the folder when it is absent.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_includes EXCLUDE REGEX "opencv4")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_includes}")
find_package(nlohmann_json 3.10 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(polyclipping REQUIRED IMPORTED_TARGET polyclipping)

add_subdirectory(core)
if(HCRT_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(raster)
add_subdirectory(render)
add_subdirectory(apps)

if(HCRT_BUILD_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HCRT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
