#pragma once
// Float images with named channels, and image files: PFM and HDR by hand, PNG through libpng,
// EXR through OpenEXR, TIFF and JPEG through libtiff and libjpeg-turbo, and reading any other
// format through OpenImageIO (the last three loaded on first use, see
// core/image/image_io_plugin.h).
//
// Pixels are stored interleaved, row by row from the top. The first three channels of a
// rendered image are linear R, G, B; further channels are AOVs (see docs/outputs.md).
//
// File formats follow the extension: .exr keeps every channel in linear float (integer IDs as
// uint32 channels); .hdr and .pfm keep linear RGB; .png, .jpg and .tif get RGB with intensities
// clipped to [0, 1] and sRGB encoded (8 bits; 16 for .tif). A file is written to a temporary
// name in the same folder and renamed into place, so a failed or interrupted write never
// leaves a partial file.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace hcrt {

struct Image {
    int width = 0;  // the pixels held
    int height = 0;
    // Where they lie in the whole frame, for a crop: pixel (0, 0) here is (x, y) there, and the
    // frame is full_width x full_height (EXR's data and display windows; 0: the image itself).
    int x = 0, y = 0;
    int full_width = 0, full_height = 0;
    std::vector<std::string> channels;
    std::vector<float> pixels;

    int channel_count() const { return static_cast<int>(channels.size()); }
    int channel_index(const std::string& name) const;  // -1 if absent
    float* at(int x, int y) {
        return &pixels[(static_cast<size_t>(y) * width + x) * channels.size()];
    }
    const float* at(int x, int y) const {
        return &pixels[(static_cast<size_t>(y) * width + x) * channels.size()];
    }
};

Image make_image(int width, int height, std::vector<std::string> channels);

// The channels that hold integer IDs (the objectID and polygonID AOVs, docs/outputs.md): a
// format that can keep them as integers (EXR) does.
inline constexpr const char* kObjectIdChannel = "objectID";
inline constexpr const char* kPolygonIdChannel = "polygonID";
inline bool is_id_channel(std::string_view name) {
    return name == kObjectIdChannel || name == kPolygonIdChannel;
}

enum class ImageFormat { exr, hdr, pfm, png, jpg, tif };

// The format for a file name, or an InputError naming the supported extensions.
ImageFormat image_format_for(const std::filesystem::path& path);
// Clipped and sRGB encoded.
inline bool is_display_format(ImageFormat format) {
    return format == ImageFormat::png || format == ImageFormat::jpg || format == ImageFormat::tif;
}

// Checks up front that `path` can be written (known extension, existing writable folder), so a
// long render never fails at its end for a typo. Throws InputError.
void check_output_path(const std::filesystem::path& path);

// Writes the image atomically; throws std::runtime_error when writing fails. A crop keeps its
// place in the frame in EXR (data window inside the display window); other formats hold the
// crop's pixels alone.
void write_image(const std::filesystem::path& path, const Image& image);

// An image file written part by part while a render finishes them, so that the render never
// holds the whole image: tiles in order (tiled_for()) or bands of whole rows from the top.
// The file is written under a temporary name and renamed into place by finish(); destroyed
// before that, it leaves nothing.
class ImageFileStream {
  public:
    // `layout`: the image's size, place in the frame and channels (its pixels unused), as
    // write_image takes them. `tile`: the tile size, or 0 for bands.
    ImageFileStream(const std::filesystem::path& path, const Image& layout, int tile);
    ~ImageFileStream();
    ImageFileStream(const ImageFileStream&) = delete;
    ImageFileStream& operator=(const ImageFileStream&) = delete;

    // Writes the next tile or band, placed in the frame by part.x and part.y.
    void write(const Image& part);
    // Closes the file and moves it into place; throws std::runtime_error when that fails.
    void finish();

  private:
    struct State;
    std::unique_ptr<State> m_state;
};

// Whether a streamed image of this format and layout is written as `box` x `box` tiles
// (EXR and TIFF, where the image starts on the box grid) rather than as bands.
bool tiled_for(ImageFormat format, const Image& layout, int box);

// Reads every channel as float; throws InputError when the file is missing, not a regular file,
// or unreadable, or when its header claims more than max_values values (the default: 2^32,
// 16 GiB of floats, and at most half this machine's memory), before they are allocated.
Image read_image(const std::filesystem::path& path, std::uint64_t max_values);
Image read_image(const std::filesystem::path& path);

// The sRGB transfer function of a linear value clipped to [0, 1].
inline float srgb_encode(float linear) {
    const float v = std::clamp(linear, 0.0f, 1.0f);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

// A linear value as the 8-bit sRGB code that PNG and JPEG files store.
inline unsigned char srgb_byte(float linear) {
    return static_cast<unsigned char>(std::lround(255.0f * srgb_encode(linear)));
}

// Image files larger than this are refused before they are opened.
inline constexpr std::uintmax_t kMaxImageFileBytes = std::uintmax_t{16} << 30;

}  // namespace hcrt
