// libFuzzer targets for every loader of user files: the scene loader, each mesh reader and the
// PNG reader.
// One source, one target per HCRT_FUZZ_TARGET value (see CMakeLists.txt). Bad input must end
// in an InputError and nothing else: any other exception, a crash, a sanitizer report or a
// hang is a bug the fuzzer reports. docs/testing.md says how to run them.

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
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
#else
#error "HCRT_FUZZ_TARGET must be 0 to 5"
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
