#include "core/image/image.h"

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>

#include <dlfcn.h>

#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include "core/check.h"
#include "core/error.h"
#include "core/file_read.h"
#include "core/image/image_io_plugin.h"
#include "core/image/image_png.h"

namespace hcrt {
namespace {

// OpenImageIO's messages may run over several lines: one line, for a one-line error.
std::string one_line(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' '))
        s.pop_back();
    std::string out;
    for (char c : s) {
        if (c == '\n')
            out += "; ";
        else if (c != '\r')
            out += c;
    }
    return out;
}

// The libraries that image.cpp loads on first use, each a module built from this tree that
// exports one ImageIoPlugin (core/image/image_io_plugin.h).
enum class Library { openimageio, openexr, tiff_jpeg };

struct LibraryFile {
    const char* name;        // the module's file name
    const char* built_path;  // where this build put it
    const char* what;        // what it wraps, for errors
};

const LibraryFile& library_file(Library library) {
    static const LibraryFile kFiles[] = {
        {"libhcrt_image_io.so", HCRT_IMAGE_IO_LIBRARY, "OpenImageIO"},
        {"libhcrt_exr.so", HCRT_EXR_LIBRARY, "OpenEXR"},
        {"libhcrt_tiff_jpeg.so", HCRT_TIFF_JPEG_LIBRARY, "libtiff and libjpeg"},
    };
    return kFiles[static_cast<int>(library)];
}

// Where a module may be: beside the executable or in ../lib from it (an installed or copied
// build), else where this build put it.
std::vector<std::string> library_candidates(const LibraryFile& file) {
    std::vector<std::string> paths;
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const std::filesystem::path dir = exe.parent_path();
        paths.push_back((dir / file.name).string());
        paths.push_back((dir / ".." / "lib" / file.name).string());
    }
    paths.push_back(file.built_path);
    return paths;
}

struct ImageIoLoad {
    std::once_flag once;
    const detail::ImageIoPlugin* plugin = nullptr;
    std::string error;
};

ImageIoLoad& library_load(Library library) {
    static ImageIoLoad loads[3];
    return loads[static_cast<int>(library)];
}

const detail::ImageIoPlugin& plugin(Library library) {
    ImageIoLoad& load = library_load(library);
    const LibraryFile& file = library_file(library);
    std::call_once(load.once, [&load, &file] {
        for (const std::string& path : library_candidates(file)) {
            std::error_code ec;
            if (!std::filesystem::exists(path, ec)) continue;
            void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!handle) {
                load.error = ::dlerror();
                continue;
            }
            using Entry = const detail::ImageIoPlugin* (*)();
            const auto entry = reinterpret_cast<Entry>(::dlsym(handle, "hcrt_image_io_plugin"));
            const detail::ImageIoPlugin* plugin = entry ? entry() : nullptr;
            if (!plugin || plugin->version != detail::kImageIoPluginVersion) {
                load.error = path + " is not this build's image library";
                continue;
            }
            load.plugin = plugin;
            return;
        }
        if (load.error.empty()) load.error = std::string(file.name) + " was not found";
    });
    if (!load.plugin) {
        throw std::runtime_error(std::string("cannot load the image library (") + file.what +
                                 "): " + load.error);
    }
    return *load.plugin;
}

// The library that writes files of `format`: all but PFM, HDR and PNG, which core writes.
Library library_for(ImageFormat format) {
    return format == ImageFormat::exr ? Library::openexr : Library::tiff_jpeg;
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
    const std::string ext = lowercase_extension(path);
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

void check_output_path(const std::filesystem::path& path) {
    image_format_for(path);
    check_output_file(path, "output image");
}

namespace {

// A file core writes itself, band by band: PFM and HDR by hand, PNG through libpng.
class CoreStream {
  public:
    virtual ~CoreStream() = default;
    virtual bool opened() const = 0;
    virtual bool write(const Image& band) = 0;
    virtual bool close() = 0;
    virtual std::string error() const { return std::strerror(errno); }
};

// A file written by hand with stdio: open, and whether every write so far has succeeded.
class StdioStream : public CoreStream {
  public:
    explicit StdioStream(const std::filesystem::path& tmp)
        : m_file(std::fopen(tmp.c_str(), "wb")) {}
    ~StdioStream() override {
        if (m_file) std::fclose(m_file);
    }
    bool opened() const override { return m_file != nullptr; }
    bool close() override {
        const bool ok = std::fclose(m_file) == 0 && m_ok;
        m_file = nullptr;
        return ok;
    }

  protected:
    std::FILE* m_file;
    bool m_ok = false;
};

// Portable float map, colour: OpenImageIO 2.4 reads it but writes 8-bit P6 under that name.
// Rows run bottom to top, so each band goes to its place in a file of the full size; a
// negative scale means little-endian floats.
class PfmStream final : public StdioStream {
  public:
    PfmStream(const std::filesystem::path& tmp, const Image& layout)
        : StdioStream(tmp), m_width(layout.width), m_height(layout.height), m_origin_y(layout.y) {
        if (!m_file) return;
        const int n = std::fprintf(m_file, "PF\n%d %d\n-1.0\n", m_width, m_height);
        m_ok = n > 0;
        m_header = n > 0 ? n : 0;
    }
    bool write(const Image& band) override {
        const size_t row = static_cast<size_t>(m_width) * 3;
        std::vector<float> rgb(row);
        const size_t nch = band.channels.size();
        for (int y = 0; m_ok && y < band.height; ++y) {
            const float* in = band.at(0, y);
            for (int x = 0; x < m_width; ++x) {
                for (int c = 0; c < 3; ++c)
                    rgb[x * 3 + c] = in[x * nch + c];
            }
            const long file_row = m_height - 1 - (band.y - m_origin_y + y);
            m_ok = std::fseek(m_file, long(m_header) + file_row * long(row * sizeof(float)),
                              SEEK_SET) == 0 &&
                   std::fwrite(rgb.data(), sizeof(float), row, m_file) == row;
        }
        return m_ok;
    }

  private:
    int m_width, m_height, m_origin_y;
    int m_header = 0;
};

// Radiance RGBE (.hdr), rows top to bottom, each pixel a shared exponent and three 8-bit
// mantissas as Ward's float2rgbe makes them (negative and non-finite values stored as 0),
// written flat: a valid encoding's largest mantissa is at least 128, so no pixel can read as
// the marker that starts a run-length encoded row.
class HdrStream final : public StdioStream {
  public:
    HdrStream(const std::filesystem::path& tmp, const Image& layout)
        : StdioStream(tmp), m_width(layout.width) {
        if (!m_file) return;
        m_ok = std::fprintf(m_file,
                            "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nSOFTWARE=hcrt\n\n-Y %d +X %d\n",
                            layout.height, layout.width) > 0;
    }
    bool write(const Image& band) override {
        std::vector<unsigned char> row(static_cast<size_t>(m_width) * 4);
        const size_t nch = band.channels.size();
        for (int y = 0; m_ok && y < band.height; ++y) {
            const float* in = band.at(0, y);
            for (int x = 0; x < m_width; ++x)
                rgbe(in + x * nch, &row[static_cast<size_t>(x) * 4]);
            m_ok = std::fwrite(row.data(), 1, row.size(), m_file) == row.size();
        }
        return m_ok;
    }
    static void rgbe(const float* rgb, unsigned char* out) {
        float c[3];
        for (int k = 0; k < 3; ++k)
            c[k] = rgb[k] > 0.0f ? std::min(rgb[k], std::numeric_limits<float>::max()) : 0.0f;
        const float v = std::max({c[0], c[1], c[2]});
        if (v < 1e-32f) {
            std::fill_n(out, 4, 0);
            return;
        }
        int e = 0;
        const float scale = std::frexp(v, &e) * 256.0f / v;
        for (int k = 0; k < 3; ++k)
            out[k] = static_cast<unsigned char>(c[k] * scale);
        out[3] = static_cast<unsigned char>(e + 128);
    }

  private:
    int m_width;
};

// libpng's stream (core/image/image_png.h) as a CoreStream.
class PngFile final : public CoreStream {
  public:
    PngFile(const std::filesystem::path& tmp, const Image& layout) : m_png(tmp, layout) {}
    bool opened() const override { return m_png.opened(); }
    bool write(const Image& band) override { return m_png.write(band); }
    bool close() override { return m_png.close(); }
    std::string error() const override { return m_png.error(); }

  private:
    detail::PngStream m_png;
};

}  // namespace

struct ImageFileStream::State {
    std::filesystem::path path;
    std::optional<PendingOutput> pending;            // the file being written
    std::unique_ptr<CoreStream> own;                 // PFM, HDR and PNG
    const detail::ImageIoPlugin* library = nullptr;  // for formats core does not write itself
    void* stream = nullptr;                          // the library's stream
    bool finished = false;

    std::string error;  // once writing has failed: why; every later write says it again

    [[noreturn]] void fail(const std::string& why) {
        abandon();
        error = "cannot write " + path.string() + (why.empty() ? "" : ": ") + one_line(why);
        throw std::runtime_error(error);
    }
    void abandon() {
        if (stream) {
            std::string ignored;
            library->close(stream, false, ignored);
            stream = nullptr;
        }
        own.reset();
        pending.reset();  // removes the file
    }
};

ImageFileStream::ImageFileStream(const std::filesystem::path& path, const Image& layout, int tile)
    : m_state(std::make_unique<State>()) {
    const ImageFormat format = image_format_for(path);
    HCRT_CHECK_GE(layout.channel_count(), 3);
    State& s = *m_state;
    s.path = path;
    // In the output's folder, unnamed until it is finished (PendingOutput).
    try {
        s.pending.emplace(path);
    } catch (const std::runtime_error& e) {
        s.fail(e.what());
    }
    const std::filesystem::path& file = s.pending->write_path();
    if (format == ImageFormat::pfm) s.own = std::make_unique<PfmStream>(file, layout);
    if (format == ImageFormat::hdr) s.own = std::make_unique<HdrStream>(file, layout);
    if (format == ImageFormat::png) s.own = std::make_unique<PngFile>(file, layout);
    if (s.own) {
        if (!s.own->opened()) s.fail(s.own->error());
        return;
    }
    std::string error;
    s.library = &plugin(library_for(format));
    s.stream = s.library->open(file.string(), layout, format, tile, error);
    if (!s.stream) s.fail(error);
}

ImageFileStream::~ImageFileStream() {
    if (m_state && !m_state->finished) m_state->abandon();
}

void ImageFileStream::write(const Image& part) {
    State& s = *m_state;
    if (!s.error.empty()) throw std::runtime_error(s.error);
    if (s.own) {
        if (!s.own->write(part)) s.fail(s.own->error());
        return;
    }
    std::string error;
    if (!s.library->write_part(s.stream, part, error)) s.fail(error);
}

void ImageFileStream::finish() {
    State& s = *m_state;
    if (!s.error.empty()) throw std::runtime_error(s.error);
    bool ok;
    std::string error;
    if (s.own) {
        ok = s.own->close();
        if (!ok) error = s.own->error();
    } else {
        void* stream = std::exchange(s.stream, nullptr);
        ok = s.library->close(stream, true, error);
    }
    if (!ok) s.fail(error);
    s.pending->commit();  // on failure the destructor removes the file
    s.finished = true;
    s.pending.reset();
}

bool tiled_for(ImageFormat format, const Image& layout, int box) {
    // TIFF tiles are multiples of 16 pixels on a side.
    if (format == ImageFormat::tif && box % 16 != 0) return false;
    if (format != ImageFormat::exr && format != ImageFormat::tif) return false;
    return layout.x % box == 0 && layout.y % box == 0;
}

void write_image(const std::filesystem::path& path, const Image& image) {
    ImageFileStream stream(path, image, 0);
    stream.write(image);
    stream.finish();
}

// Portable float maps, written by hand for the same reason they are written by hand: a
// header ("PF" colour or "Pf" grey, width and height, scale whose sign gives the byte order)
// and rows bottom to top. The header's size must be exactly what the file holds.
Image read_pfm(const std::filesystem::path& path, const std::string& bytes, uint64_t max_values) {
    const std::string file = path.string();
    size_t pos = 0;
    auto word = [&]() {
        while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos])))
            ++pos;
        const size_t start = pos;
        while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos])))
            ++pos;
        return bytes.substr(start, pos - start);
    };
    const std::string magic = word();
    const int channels = magic == "PF" ? 3 : magic == "Pf" ? 1 : 0;
    if (channels == 0)
        throw InputError(file, "", "not a PFM image: it does not begin with PF or Pf");
    const std::string w = word(), h = word(), scale_text = word();
    auto dimension = [&](const std::string& t) {
        if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos ||
            std::stol(t) == 0) {
            throw InputError(file, "the header", "'" + t + "' is not an image size");
        }
        return std::stol(t);
    };
    const long width = dimension(w), height = dimension(h);
    char* stop = nullptr;
    const double scale = std::strtod(scale_text.c_str(), &stop);
    if (scale_text.empty() || *stop != '\0' || !(scale != 0.0) || !std::isfinite(scale)) {
        throw InputError(file, "the header", "'" + scale_text + "' is not a PFM scale");
    }
    ++pos;  // the one whitespace character that ends the header
    const uint64_t expected = uint64_t(width) * uint64_t(height) * channels * 4;
    const uint64_t have = bytes.size() >= pos ? bytes.size() - pos : 0;
    if (have != expected) {
        throw InputError(file, "the header",
                         "a " + w + " x " + h + " PFM holds " + std::to_string(expected) +
                             " bytes of pixels, but the file has " + std::to_string(have));
    }
    if (uint64_t(width) * uint64_t(height) * 3 > max_values) {
        throw InputError(file, "the header", detail::too_many_values(width, height, 3, max_values));
    }
    Image image = make_image(static_cast<int>(width), static_cast<int>(height), {"R", "G", "B"});
    const bool swap = (scale > 0.0) != (std::endian::native == std::endian::big);
    const char* p = bytes.data() + pos;
    for (long y = height - 1; y >= 0; --y) {
        for (long x = 0; x < width; ++x) {
            float* out = image.at(static_cast<int>(x), static_cast<int>(y));
            for (int c = 0; c < channels; ++c, p += 4) {
                unsigned char b[4];
                std::memcpy(b, p, 4);
                if (swap) std::reverse(b, b + 4);
                std::memcpy(&out[c], b, 4);
            }
            if (channels == 1) out[1] = out[2] = out[0];
        }
    }
    return image;
}

Image read_image(const std::filesystem::path& path, uint64_t max_values) {
    check_input_file(path, "image", kMaxImageFileBytes);
    // PFM by hand, PNG through libpng, EXR through OpenEXR, and any format OpenImageIO reads.
    const std::string ext = lowercase_extension(path);
    if (ext == ".pfm") {
        return read_pfm(path, read_input_file(path, "image", kMaxImageFileBytes), max_values);
    }
    if (ext == ".png") {
        return detail::read_png(path.string(), read_input_file(path, "image", kMaxImageFileBytes),
                                max_values);
    }
    Image image;
    std::string error;
    const Library library = ext == ".exr" ? Library::openexr : Library::openimageio;
    if (!plugin(library).read(path.string(), max_values, image, error)) {
        throw InputError(path.string(), "", "cannot read the image: " + one_line(error));
    }
    return image;
}

Image read_image(const std::filesystem::path& path) {
    // A header may claim any size: what could not fit is refused rather than allocated.
    const double half_memory = 0.5 * physical_memory_bytes() / sizeof(float);
    const uint64_t limit = uint64_t{1} << 32;
    return read_image(path, half_memory > 0 && half_memory < double(limit)
                                ? static_cast<uint64_t>(half_memory)
                                : limit);
}

}  // namespace hcrt
