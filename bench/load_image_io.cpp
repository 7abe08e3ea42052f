// Loads libhcrt_image_io.so (OpenImageIO and its dependencies), or with `exr` libhcrt_exr.so
// (OpenEXR), and exits: the library load alone, the baseline bench/startup.py measures hcrt's
// start-up against.

#include <dlfcn.h>

#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
    const bool exr = argc > 1 && std::strcmp(argv[1], "exr") == 0;
    const char* path = exr ? HCRT_EXR_LIBRARY : HCRT_IMAGE_IO_LIBRARY;
    if (!::dlopen(path, RTLD_NOW | RTLD_LOCAL)) {
        std::fprintf(stderr, "load_image_io: %s\n", ::dlerror());
        return 1;
    }
    return 0;
}
