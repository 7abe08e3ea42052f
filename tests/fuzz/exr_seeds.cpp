// Writes the EXR fuzz target's seed corpus into the folder given: small images as hcrt writes
// them, in scanlines and in tiles, with three channels and with every AOV channel, and one
// whose first attribute claims 1.6 GB (OpenEXR would allocate that before reading it: the
// header checks must refuse it).
//   exr_seeds FOLDER

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "core/image/image.h"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: exr_seeds FOLDER\n");
        return 2;
    }
    using namespace hcrt;
    const std::filesystem::path folder = argv[1];
    struct Seed {
        const char* name;
        int width, height, tile;
        std::vector<std::string> channels;
    };
    const std::vector<std::string> rgb{"R", "G", "B"};
    const std::vector<std::string> aovs{"R",   "G",   "B",   "P.X", "P.Y",
                                        "P.Z", "N.X", "N.Y", "N.Z", "Z"};
    const Seed seeds[] = {
        {"scanlines.exr", 8, 5, 0, rgb},
        {"tiles.exr", 20, 12, 8, rgb},
        {"aovs.exr", 6, 4, 0, aovs},
        {"one.exr", 1, 1, 0, rgb},
    };
    for (const Seed& s : seeds) {
        Image image = make_image(s.width, s.height, s.channels);
        for (size_t i = 0; i < image.pixels.size(); ++i)
            image.pixels[i] = static_cast<float>(i % 17) / 16.0f;
        image.full_width = s.width;
        image.full_height = s.height;
        ImageFileStream stream(folder / s.name, image, s.tile);
        stream.write(image);
        stream.finish();
    }
    std::ifstream in(folder / "scanlines.exr", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string attribute = std::string("zz\0opaque\0", 10) + std::string("\0\0\0\x60", 4);
    std::ofstream(folder / "claims.exr", std::ios::binary)
        << bytes.substr(0, 8) + attribute + bytes.substr(8);
    return 0;
}
