// Loads libhcrt_image_io.so (OpenImageIO and its dependencies) and exits: the library load
// alone, the baseline bench/startup.py measures hcrt's start-up against.

#include <dlfcn.h>

#include <cstdio>

int main() {
    if (!::dlopen(HCRT_IMAGE_IO_LIBRARY, RTLD_NOW | RTLD_LOCAL)) {
        std::fprintf(stderr, "load_image_io: %s\n", ::dlerror());
        return 1;
    }
    return 0;
}
