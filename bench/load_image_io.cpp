// Loads one image module and exits: libhcrt_image_io.so (OpenImageIO and its dependencies),
// or with `exr` libhcrt_exr.so (OpenEXR), or with `tiff` libhcrt_tiff_jpeg.so (libtiff and
// libjpeg-turbo). The library load alone, the baseline bench/startup.py measures hcrt's
// start-up against.

#include <dlfcn.h>

#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
    const char* which = argc > 1 ? argv[1] : "";
    const char* path = std::strcmp(which, "exr") == 0    ? HCRT_EXR_LIBRARY
                       : std::strcmp(which, "tiff") == 0 ? HCRT_TIFF_JPEG_LIBRARY
                                                         : HCRT_IMAGE_IO_LIBRARY;
    if (!::dlopen(path, RTLD_NOW | RTLD_LOCAL)) {
        std::fprintf(stderr, "load_image_io: %s\n", ::dlerror());
        return 1;
    }
    return 0;
}
