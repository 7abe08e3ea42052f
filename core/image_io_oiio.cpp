// Image files through OpenImageIO: the whole of libhcrt_image_io.so, loaded on first use by
// core/image.cpp (see core/image_io_plugin.h for why).

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>

#include <cmath>
#include <cstdio>
#include <cstring>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imageio.h>

#include "core/image_io_plugin.h"

namespace hcrt {
namespace {

// At most 2^32 float values (16 GiB) per image: the largest render hcrt makes with every AOV.
constexpr uint64_t kMaxImageValues = uint64_t{1} << 32;

bool is_id_channel(const std::string& name) {
    return name == "objectID" || name == "polygonID";
}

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

bool write_with_oiio(const std::string& path, const Image& image, ImageFormat format,
                     std::string& error) {
    const QuietStderr quiet;
    const size_t pixel_count = static_cast<size_t>(image.width) * image.height;
    OIIO::ImageSpec spec;
    std::vector<float> float_data;
    std::vector<float> native;
    std::vector<unsigned char> byte_data;
    std::vector<uint16_t> short_data;
    const void* data = nullptr;
    OIIO::TypeDesc data_type = OIIO::TypeDesc::FLOAT;

    if (format == ImageFormat::exr) {
        spec = OIIO::ImageSpec(image.width, image.height, image.channel_count(),
                               OIIO::TypeDesc::FLOAT);
        spec.channelnames = image.channels;
        bool any_id = false;
        for (const auto& c : image.channels)
            any_id |= is_id_channel(c);
        if (any_id) {
            // Integer IDs are written exactly, as uint32 channels: the buffer is handed over in
            // the file's own per-channel formats (OpenImageIO would normalize float to uint).
            spec.channelformats.clear();
            for (const auto& c : image.channels) {
                spec.channelformats.push_back(is_id_channel(c) ? OIIO::TypeDesc::UINT
                                                               : OIIO::TypeDesc::FLOAT);
            }
            native.resize(image.pixels.size());
            for (size_t i = 0; i < image.pixels.size(); ++i) {
                const std::string& name = image.channels[i % image.channels.size()];
                if (is_id_channel(name)) {
                    const uint32_t id = static_cast<uint32_t>(image.pixels[i]);
                    std::memcpy(&native[i], &id, 4);
                } else {
                    native[i] = image.pixels[i];
                }
            }
            data = native.data();
            data_type = OIIO::TypeDesc::UNKNOWN;
        }
        for (int c = 0; c < image.channel_count(); ++c) {
            if (image.channels[c] == "A") spec.alpha_channel = c;
            if (image.channels[c] == "Z") spec.z_channel = c;
        }
        spec.attribute("compression", "zip");
        // A crop is its data window inside the whole frame, the display window.
        spec.x = image.x;
        spec.y = image.y;
        spec.full_x = 0;
        spec.full_y = 0;
        spec.full_width = image.full_width > 0 ? image.full_width : image.x + image.width;
        spec.full_height = image.full_height > 0 ? image.full_height : image.y + image.height;
        if (!any_id) data = image.pixels.data();
    } else {
        spec = OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT);
        float_data.resize(pixel_count * 3);
        for (size_t i = 0; i < pixel_count; ++i) {
            for (int c = 0; c < 3; ++c)
                float_data[i * 3 + c] = image.pixels[i * image.channels.size() + c];
        }
        data = float_data.data();
        if (format == ImageFormat::png || format == ImageFormat::jpg) {
            spec.set_format(OIIO::TypeDesc::UINT8);
            byte_data.resize(float_data.size());
            for (size_t i = 0; i < float_data.size(); ++i) {
                byte_data[i] =
                    static_cast<unsigned char>(std::lround(255.0f * srgb_encode(float_data[i])));
            }
            data = byte_data.data();
            data_type = OIIO::TypeDesc::UINT8;
            if (format == ImageFormat::jpg) spec.attribute("Compression", "jpeg:95");
        } else if (format == ImageFormat::tif) {
            spec.set_format(OIIO::TypeDesc::UINT16);
            short_data.resize(float_data.size());
            for (size_t i = 0; i < float_data.size(); ++i) {
                short_data[i] =
                    static_cast<uint16_t>(std::lround(65535.0f * srgb_encode(float_data[i])));
            }
            data = short_data.data();
            data_type = OIIO::TypeDesc::UINT16;
        }
        if (is_display_format(format)) spec.attribute("oiio:ColorSpace", "sRGB");
    }
    spec.attribute("Software", "hcrt");
    // Same scene and seed, same bytes: OpenImageIO would stamp EXR and TIFF files with the
    // time of writing.
    spec.attribute("DateTime", "");

    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        error = OIIO::geterror();
        return false;
    }
    bool ok = out->open(path, spec);
    if (ok) ok = out->write_image(data_type, data);
    if (ok) ok = out->close();
    if (!ok) error = out->geterror();
    return ok;
}

bool read_with_oiio(const std::string& path, Image& image, std::string& error) {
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
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || values > kMaxImageValues) {
        error = "its header claims " + std::to_string(spec.width) + " x " +
                std::to_string(spec.height) + " pixels of " + std::to_string(spec.nchannels) +
                " channels, beyond what hcrt reads";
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

const detail::ImageIoPlugin kPlugin{detail::kImageIoPluginVersion, &write_with_oiio,
                                    &read_with_oiio};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::ImageIoPlugin*
hcrt_image_io_plugin() {
    return &hcrt::kPlugin;
}
