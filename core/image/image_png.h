#pragma once
// PNG files through libpng, linked into core: PNG is the format most renders are written to,
// and libpng loads far faster than OpenImageIO (core/image/image_io_plugin.h). Used by
// core/image/image.cpp only.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "core/image/image.h"

namespace hcrt::detail {

// An 8-bit sRGB PNG written band by band, from the top: each band holds whole rows and follows
// the one before. Pixels are clipped and encoded by srgb_byte(); the file says it is sRGB.
class PngStream {
  public:
    // Opens `path` for an image of `layout`'s size (its pixels unused).
    PngStream(const std::filesystem::path& path, const Image& layout);
    ~PngStream();
    PngStream(const PngStream&) = delete;
    PngStream& operator=(const PngStream&) = delete;

    bool opened() const;
    bool write(const Image& band);
    // Writes the file's end and closes it.
    bool close();
    // Why the last call failed.
    std::string error() const;

  private:
    struct State;
    std::unique_ptr<State> m_state;
};

// Decodes a whole PNG file held in `bytes`: grey, grey and alpha, RGB or RGBA (palettes and
// transparency expanded), 1 to 16 bits, interlaced or not. Values are the stored ones scaled to
// [0, 1] (not linearized). Throws InputError naming `file`, also where the header claims more
// than `max_values` values.
Image read_png(const std::string& file, const std::string& bytes, uint64_t max_values);

}  // namespace hcrt::detail
