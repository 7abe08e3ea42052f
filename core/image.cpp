#include "core/image.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imageio.h>

#include "core/check.h"
#include "core/error.h"

namespace hcrt {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

bool is_id_channel(const std::string& name) {
    return name == "objectID" || name == "polygonID";
}

void move_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error("cannot move the finished image into place at " + path.string());
    }
}

// Portable float map, colour: OpenImageIO 2.4 reads it but writes 8-bit P6 under that name.
// Rows run bottom to top; a negative scale means little-endian floats.
void write_pfm(const std::filesystem::path& tmp, const std::filesystem::path& path, int width,
               int height, const std::vector<float>& rgb) {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write " + path.string());
    bool ok = std::fprintf(f, "PF\n%d %d\n-1.0\n", width, height) > 0;
    for (int y = height - 1; ok && y >= 0; --y) {
        const size_t row = static_cast<size_t>(width) * 3;
        ok = std::fwrite(rgb.data() + static_cast<size_t>(y) * row, sizeof(float), row, f) == row;
    }
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) {
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error("cannot write " + path.string());
    }
    move_into_place(tmp, path);
}

}  // namespace

int Image::channel_index(const std::string& name) const {
    for (size_t i = 0; i < channels.size(); ++i) {
        if (channels[i] == name) return static_cast<int>(i);
    }
    return -1;
}

Image make_image(int width, int height, std::vector<std::string> channels) {
    Image image;
    image.width = width;
    image.height = height;
    image.channels = std::move(channels);
    image.pixels.assign(static_cast<size_t>(width) * height * image.channels.size(), 0.0f);
    return image;
}

ImageFormat image_format_for(const std::filesystem::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext == ".exr") return ImageFormat::exr;
    if (ext == ".hdr") return ImageFormat::hdr;
    if (ext == ".pfm") return ImageFormat::pfm;
    if (ext == ".png") return ImageFormat::png;
    if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::jpg;
    if (ext == ".tif" || ext == ".tiff") return ImageFormat::tif;
    throw InputError(path.string(), "",
                     "unknown image extension '" + path.extension().string() +
                         "' (use .exr, .hdr, .pfm, .png, .jpg or .tif)");
}

bool is_display_format(ImageFormat format) {
    return format == ImageFormat::png || format == ImageFormat::jpg || format == ImageFormat::tif;
}

void check_output_path(const std::filesystem::path& path) {
    image_format_for(path);
    std::filesystem::path folder = path.parent_path();
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec)) {
        throw InputError(path.string(), "", "the folder '" + folder.string() + "' does not exist");
    }
    if (::access(folder.c_str(), W_OK) != 0) {
        throw InputError(path.string(), "", "the folder '" + folder.string() + "' is not writable");
    }
    if (std::filesystem::is_directory(path, ec)) {
        throw InputError(path.string(), "", "the output is a folder, not a file name");
    }
}

float srgb_encode(float linear) {
    const float v = std::clamp(linear, 0.0f, 1.0f);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

void write_image(const std::filesystem::path& path, const Image& image) {
    const ImageFormat format = image_format_for(path);
    HCRT_CHECK_GE(image.channel_count(), 3);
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

    // Temporary name in the same folder, same extension so OpenImageIO picks the format.
    const std::filesystem::path tmp =
        path.parent_path() / ("." + path.stem().string() + ".tmp" + std::to_string(::getpid()) +
                              path.extension().string());
    if (format == ImageFormat::pfm) {
        write_pfm(tmp, path, image.width, image.height, float_data);
        return;
    }
    auto out = OIIO::ImageOutput::create(tmp.string());
    if (!out) throw std::runtime_error("cannot write " + path.string() + ": " + OIIO::geterror());
    bool ok = out->open(tmp.string(), spec);
    if (ok) ok = out->write_image(data_type, data);
    if (ok) ok = out->close();
    if (!ok) {
        const std::string message = out->geterror();
        out.reset();
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw std::runtime_error("cannot write " + path.string() + ": " + message);
    }
    out.reset();
    move_into_place(tmp, path);
}

Image read_image(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        throw InputError(path.string(), "", "the file does not exist");
    }
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw InputError(path.string(), "", "cannot read the image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    Image image = make_image(spec.width, spec.height, spec.channelnames);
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
    if (!ok) throw InputError(path.string(), "", "cannot read the image: " + in->geterror());
    in->close();
    return image;
}

}  // namespace hcrt
