// Reading image files through OpenImageIO, for `hcrt compare`: the whole of
// libhcrt_image_io.so, loaded on first use by core/image/image.cpp (see
// core/image/image_io_plugin.h for why). hcrt writes every format with other libraries.

#include <fcntl.h>
#include <unistd.h>
#include <algorithm>

#include <cstdio>
#include <cstring>
#include <memory>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imageio.h>

#include "core/image/image_io_plugin.h"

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

const detail::ImageIoPlugin kPlugin{detail::kImageIoPluginVersion, nullptr, nullptr, nullptr,
                                    &read_with_oiio};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::ImageIoPlugin*
hcrt_image_io_plugin() {
    return &hcrt::kPlugin;
}
