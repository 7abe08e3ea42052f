// Image files through OpenImageIO: the whole of libhcrt_image_io.so, loaded on first use by
// core/image.cpp (see core/image_io_plugin.h for why).

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imageio.h>

#include "core/image_io_plugin.h"

namespace hcrt {
namespace {

// The format libraries under OpenImageIO (libpng, libtiff, ...) print their complaints to
// stderr themselves; while one is at work stderr goes nowhere, and what went wrong reaches
// the user once, in the error line hcrt prints (OpenImageIO's geterror() holds it).
class QuietStderr {
  public:
    QuietStderr() {
        std::fflush(stderr);
        m_saved = ::dup(2);
        const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (null >= 0) {
            ::dup2(null, 2);
            ::close(null);
        }
    }
    ~QuietStderr() {
        std::fflush(stderr);
        if (m_saved >= 0) {
            ::dup2(m_saved, 2);
            ::close(m_saved);
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

  private:
    int m_saved = -1;
};

// An image file being written, part by part: JPEG or TIFF (EXR and PNG have libraries of
// their own, PFM and HDR are written by core).
struct OutputStream {
    std::unique_ptr<OIIO::ImageOutput> out;
    ImageFormat format;
    bool tiled = false;              // TIFF tiles
    int origin_x = 0, origin_y = 0;  // where the image's first pixel lies in the frame
};

// The file's spec for an image laid out as `layout` (its pixels unused): RGB, its pixels
// alone (a crop's place in the frame is kept by EXR only).
OIIO::ImageSpec spec_for(const Image& layout, ImageFormat format, int tile) {
    OIIO::ImageSpec spec(
        layout.width, layout.height, 3,
        format == ImageFormat::jpg ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
    if (format == ImageFormat::jpg) spec.attribute("Compression", "jpeg:95");
    if (is_display_format(format)) spec.attribute("oiio:ColorSpace", "sRGB");
    if (tile > 0) {
        spec.tile_width = tile;
        spec.tile_height = tile;
    }
    spec.attribute("Software", "hcrt");
    // Same scene and seed, same bytes: OpenImageIO would stamp TIFF files with the time of
    // writing.
    spec.attribute("DateTime", "");
    return spec;
}

void* open_with_oiio(const std::string& path, const Image& layout, ImageFormat format, int tile,
                     std::string& error) {
    const QuietStderr quiet;
    if (format != ImageFormat::jpg && format != ImageFormat::tif) {
        error = "libhcrt_image_io.so writes JPEG and TIFF only";
        return nullptr;
    }
    auto stream = std::make_unique<OutputStream>();
    stream->format = format;
    stream->origin_x = layout.x;
    stream->origin_y = layout.y;
    stream->out = OIIO::ImageOutput::create(path);
    if (!stream->out) {
        error = OIIO::geterror();
        return nullptr;
    }
    stream->tiled = tile > 0;
    const OIIO::ImageSpec spec = spec_for(layout, format, stream->tiled ? tile : 0);
    if (!stream->out->open(path, spec)) {
        error = stream->out->geterror();
        return nullptr;
    }
    return stream.release();
}

// Writes `part` (a tile, or a band of whole rows) where it lies in the image.
bool write_part_with_oiio(void* handle, const Image& part, std::string& error) {
    const QuietStderr quiet;
    auto* stream = static_cast<OutputStream*>(handle);
    const OIIO::ImageSpec& spec = stream->out->spec();
    const size_t count = static_cast<size_t>(part.width) * part.height;
    const size_t nch = part.channels.size();
    std::vector<unsigned char> bytes;
    std::vector<uint16_t> shorts;
    const void* data;
    OIIO::TypeDesc type;
    if (stream->format == ImageFormat::jpg) {
        bytes.resize(count * 3);
        for (size_t i = 0; i < count; ++i) {
            for (int c = 0; c < 3; ++c)
                bytes[i * 3 + c] = srgb_byte(part.pixels[i * nch + c]);
        }
        data = bytes.data();
        type = OIIO::TypeDesc::UINT8;
    } else {
        shorts.resize(count * 3);
        for (size_t i = 0; i < count; ++i) {
            for (int c = 0; c < 3; ++c) {
                shorts[i * 3 + c] = static_cast<uint16_t>(
                    std::lround(65535.0f * srgb_encode(part.pixels[i * nch + c])));
            }
        }
        data = shorts.data();
        type = OIIO::TypeDesc::UINT16;
    }
    // The file's pixel (0, 0) is the image's first pixel: parts are placed by their offset
    // from the image's corner in the frame.
    const int x = part.x - stream->origin_x, y = part.y - stream->origin_y;
    bool ok;
    if (stream->tiled) {
        // TIFF: a whole tile, zero past the image's edge. OpenImageIO would pad an edge tile
        // with whatever its buffer held, and TIFF stores the padding. (TIFF here is RGB of one
        // format, the case write_tile takes.)
        const size_t pixel_bytes = type.size() * spec.nchannels;
        const size_t row_bytes = static_cast<size_t>(part.width) * pixel_bytes;
        std::vector<unsigned char> tile(
            static_cast<size_t>(spec.tile_width) * spec.tile_height * pixel_bytes, 0);
        for (int r = 0; r < part.height; ++r) {
            std::memcpy(tile.data() + static_cast<size_t>(r) * spec.tile_width * pixel_bytes,
                        static_cast<const unsigned char*>(data) + r * row_bytes, row_bytes);
        }
        ok = stream->out->write_tile(x, y, 0, type, tile.data());
    } else {
        ok = stream->out->write_scanlines(y, y + part.height, 0, type, data);
    }
    if (!ok) error = stream->out->geterror();
    return ok;
}

// Closes the file and frees the stream; after an error, frees it only.
bool close_with_oiio(void* handle, bool keep, std::string& error) {
    const QuietStderr quiet;
    std::unique_ptr<OutputStream> stream(static_cast<OutputStream*>(handle));
    if (!keep) return true;
    const bool ok = stream->out->close();
    if (!ok) error = stream->out->geterror();
    return ok;
}

bool read_with_oiio(const std::string& path, uint64_t max_values, Image& image,
                    std::string& error) {
    const QuietStderr quiet;
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        error = OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    // Sizes come from the file's header: checked before anything is allocated for them.
    const uint64_t values = uint64_t(std::max(spec.width, 0)) * uint64_t(std::max(spec.height, 0)) *
                            uint64_t(std::max(spec.nchannels, 0));
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || values > max_values) {
        error = detail::too_many_values(spec.width, spec.height, spec.nchannels, max_values);
        return false;
    }
    image.width = spec.width;
    image.height = spec.height;
    image.x = spec.x - spec.full_x;
    image.y = spec.y - spec.full_y;
    image.full_width = spec.full_width;
    image.full_height = spec.full_height;
    image.channels = spec.channelnames;
    image.pixels.assign(static_cast<size_t>(spec.width) * spec.height * spec.nchannels, 0.0f);
    bool ok = true;
    if (spec.channelformats.empty()) {
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
        // Mixed channel formats (float colour, uint32 IDs): read natively, convert by channel.
        std::vector<unsigned char> raw(spec.image_bytes(true));
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UNKNOWN, raw.data());
        const unsigned char* p = raw.data();
        for (size_t i = 0; ok && i < image.pixels.size(); ++i) {
            const OIIO::TypeDesc t = spec.channelformats[i % spec.nchannels];
            if (t == OIIO::TypeDesc::UINT) {
                uint32_t v;
                std::memcpy(&v, p, 4);
                image.pixels[i] = static_cast<float>(v);
            } else if (t == OIIO::TypeDesc::FLOAT) {
                std::memcpy(&image.pixels[i], p, 4);
            } else if (t == OIIO::TypeDesc::HALF) {
                ok = OIIO::convert_types(t, p, OIIO::TypeDesc::FLOAT, &image.pixels[i], 1);
            } else {
                ok = false;
            }
            p += t.size();
        }
    }
    if (!ok) error = in->geterror();
    in->close();
    return ok;
}

const detail::ImageIoPlugin kPlugin{detail::kImageIoPluginVersion, &open_with_oiio,
                                    &write_part_with_oiio, &close_with_oiio, &read_with_oiio};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::ImageIoPlugin*
hcrt_image_io_plugin() {
    return &hcrt::kPlugin;
}
