// libFuzzer targets for every loader of user files: the scene loader, each mesh reader, the
// PNG reader and the EXR reader (OpenEXR's module, behind the header checks of
// core/image/image_io_exr.cpp).
// One source, one target per HCRT_FUZZ_TARGET value (see CMakeLists.txt). Bad input must end
// in an InputError and nothing else: any other exception, a crash, a sanitizer report or a
// hang is a bug the fuzzer reports. docs/testing.md says how to run them.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include <unistd.h>

#include "core/error.h"
#include "core/image/image.h"
#include "core/image/image_png.h"
#include "core/mesh/mesh.h"
#include "core/scene/scene_loader.h"

namespace {

void load(const std::string& bytes) {
    using namespace hcrt;
#if HCRT_FUZZ_TARGET == 0
    // Mesh files a scene names are looked up in a folder that does not exist.
    load_scene_from_text(bytes, "fuzz.json", "/nonexistent-hcrt-fuzz");
#elif HCRT_FUZZ_TARGET == 1
    read_obj(bytes, "/nonexistent-hcrt-fuzz/fuzz.obj", false);
#elif HCRT_FUZZ_TARGET == 2
    read_ply(bytes, "fuzz.ply");
#elif HCRT_FUZZ_TARGET == 3
    read_stl(bytes, "fuzz.stl");
#elif HCRT_FUZZ_TARGET == 4
    read_gltf(bytes, "/nonexistent-hcrt-fuzz/fuzz.gltf");
#elif HCRT_FUZZ_TARGET == 5
    // At most 2^26 values (256 MB of floats), within the fuzzer's memory limit.
    detail::read_png("fuzz.png", bytes, uint64_t{1} << 26);
#elif HCRT_FUZZ_TARGET == 6
    // The EXR reader reads files by name: the input goes to a file of this process's, in
    // memory where /dev/shm is there. At most 2^26 values, as for PNG.
    static const std::filesystem::path file =
        (std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                   : std::filesystem::temp_directory_path()) /
        ("hcrt-fuzz-" + std::to_string(::getpid()) + ".exr");
    std::FILE* f = std::fopen(file.c_str(), "wb");
    if (!f) return;
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    std::fclose(f);
    if (written) read_image(file, uint64_t{1} << 26);
#else
#error "HCRT_FUZZ_TARGET must be 0 to 6"
#endif
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try {
        load(std::string(reinterpret_cast<const char*>(data), size));
    } catch (const hcrt::InputError&) {
        // The expected end of bad input.
    }
    return 0;
}
