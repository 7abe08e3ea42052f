# Images in memory and their files: PFM and HDR by hand, PNG through libpng, and modules
# opened on first use (image_io_plugin.h) for the rest.
add_library(hcrt_image STATIC
  image.cpp
  image_png.cpp
)
target_link_libraries(hcrt_image PUBLIC hcrt_base PRIVATE PNG::PNG ${CMAKE_DL_LIBS})

# An image module: a library of its own that image.cpp opens on first use
# (core/image/image_io_plugin.h), exporting only its plugin table.
function(hcrt_add_image_module name source library)
  add_library(${name} MODULE ${source})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${library})
  set_target_properties(${name} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endfunction()

# OpenImageIO: linking it into every program would make each one load its ~260 shared
# libraries at start-up; only `hcrt compare` reads through it. OpenEXR, and libtiff with
# libjpeg-turbo, load in milliseconds, paid only by programs that use their formats.
hcrt_add_image_module(hcrt_image_io image_io_oiio.cpp OpenImageIO::OpenImageIO)
hcrt_add_image_module(hcrt_exr image_io_exr.cpp OpenEXR::OpenEXR)
hcrt_add_image_module(hcrt_tiff_jpeg image_io_tiff_jpeg.cpp "TIFF::TIFF;JPEG::JPEG")
target_compile_definitions(hcrt_image PRIVATE
  HCRT_IMAGE_IO_LIBRARY="$<TARGET_FILE:hcrt_image_io>"
  HCRT_EXR_LIBRARY="$<TARGET_FILE:hcrt_exr>"
  HCRT_TIFF_JPEG_LIBRARY="$<TARGET_FILE:hcrt_tiff_jpeg>")
add_dependencies(hcrt_image hcrt_image_io hcrt_exr hcrt_tiff_jpeg)
