#include "core/image/image_png.h"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <vector>

#include "core/error.h"
#include "core/image/image_io_plugin.h"

namespace hcrt::detail {
namespace {

// libpng reports an error by calling its error function, which must not return; it jumps back
// to the setjmp() of the call into libpng that failed. Every such call below sits in a small
// function whose frame holds nothing with a destructor, so the jump skips no C++ cleanup; the
// message is kept in a plain buffer for the caller.
struct PngMessage {
    char text[240] = "";
};

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
    auto* out = static_cast<PngMessage*>(png_get_error_ptr(png));
    std::snprintf(out->text, sizeof out->text, "%s", message);
    png_longjmp(png, 1);
}

// Warnings (an unknown chunk, a bad ancillary CRC) do not stop a read or write.
void on_png_warning(png_structp, png_const_charp) {}

// Writing to the file (its io pointer), saying why a write failed (libpng's own writer says
// only "Write Error").
void write_bytes(png_structp png, png_bytep data, size_t count) {
    auto* file = static_cast<std::FILE*>(png_get_io_ptr(png));
    if (std::fwrite(data, 1, count, file) != count) png_error(png, std::strerror(errno));
}

void flush_bytes(png_structp png) {
    if (std::fflush(static_cast<std::FILE*>(png_get_io_ptr(png))) != 0)
        png_error(png, std::strerror(errno));
}

bool begin_write(png_structp png, png_infop info, std::FILE* file, int width, int height) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_write_fn(png, file, write_bytes, flush_bytes);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    // sRGB, with the gAMA and cHRM chunks that say the same to older readers.
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_ABSOLUTE);
    png_text text{};
    text.compression = PNG_TEXT_COMPRESSION_NONE;
    text.key = const_cast<char*>("Software");
    text.text = const_cast<char*>("hcrt");
    png_set_text(png, info, &text, 1);
    png_write_info(png, info);
    return true;
}

bool write_row(png_structp png, const unsigned char* row) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_write_row(png, row);
    return true;
}

bool end_write(png_structp png) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_write_end(png, nullptr);
    return true;
}

}  // namespace

struct PngStream::State {
    std::FILE* file = nullptr;
    png_structp png = nullptr;
    png_infop info = nullptr;
    int width = 0, height = 0, rows_written = 0;
    PngMessage message;
    std::vector<unsigned char> row;
    bool ok = false;
};

PngStream::PngStream(const std::filesystem::path& path, const Image& layout)
    : m_state(std::make_unique<State>()) {
    State& s = *m_state;
    s.width = layout.width;
    s.height = layout.height;
    s.row.resize(static_cast<size_t>(layout.width) * 3);
    s.file = std::fopen(path.c_str(), "wb");
    if (!s.file) {
        std::snprintf(s.message.text, sizeof s.message.text, "%s", std::strerror(errno));
        return;
    }
    s.png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &s.message, on_png_error, on_png_warning);
    if (s.png) s.info = png_create_info_struct(s.png);
    if (!s.info) {
        std::snprintf(s.message.text, sizeof s.message.text, "out of memory");
        return;
    }
    s.ok = begin_write(s.png, s.info, s.file, s.width, s.height);
}

PngStream::~PngStream() {
    State& s = *m_state;
    if (s.png) png_destroy_write_struct(&s.png, &s.info);
    if (s.file) std::fclose(s.file);
}

bool PngStream::opened() const {
    return m_state->ok;
}

bool PngStream::write(const Image& band) {
    State& s = *m_state;
    const size_t nch = band.channels.size();
    for (int y = 0; s.ok && y < band.height; ++y) {
        if (s.rows_written >= s.height) {
            std::snprintf(s.message.text, sizeof s.message.text, "more rows than the image has");
            s.ok = false;
            break;
        }
        const float* in = band.at(0, y);
        for (int x = 0; x < s.width; ++x) {
            for (int c = 0; c < 3; ++c)
                s.row[static_cast<size_t>(x) * 3 + c] = srgb_byte(in[x * nch + c]);
        }
        s.ok = write_row(s.png, s.row.data());
        ++s.rows_written;
    }
    return s.ok;
}

bool PngStream::close() {
    State& s = *m_state;
    if (s.ok && s.rows_written != s.height) {
        std::snprintf(s.message.text, sizeof s.message.text, "%d of its %d rows were written",
                      s.rows_written, s.height);
        s.ok = false;
    }
    if (s.ok) s.ok = end_write(s.png);
    png_destroy_write_struct(&s.png, &s.info);
    const bool flushed = std::fclose(s.file) == 0;
    s.file = nullptr;
    if (s.ok && !flushed) {
        std::snprintf(s.message.text, sizeof s.message.text, "%s", std::strerror(errno));
        s.ok = false;
    }
    return s.ok;
}

std::string PngStream::error() const {
    return m_state->message.text;
}

namespace {

// Deflate packs at most 1032 bytes into one.
constexpr uint64_t kMaxDeflateRatio = 1032;

// The file in memory, read by libpng through read_bytes().
struct PngSource {
    PngMessage message;
    const unsigned char* data = nullptr;
    size_t size = 0, pos = 0;
};

void read_bytes(png_structp png, png_bytep out, size_t count) {
    auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
    if (count > source->size - source->pos) png_error(png, "the file ends early");
    std::memcpy(out, source->data + source->pos, count);
    source->pos += count;
}

struct PngHeader {
    png_uint_32 width = 0, height = 0;
    int channels = 0, bit_depth = 0;
    size_t row_bytes = 0;
};

// Reads the chunks before the pixels and sets up the expansion to 8 or 16 bits per channel.
bool read_header(png_structp png, png_infop info, PngSource& source, PngHeader& header) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_read_fn(png, &source, read_bytes);
    // What a compressed text or profile may inflate to: at most what the file's bytes could
    // hold, deflated. (Raw chunk lengths are checked against the file in read_png(): this
    // libpng holds a text chunk's buffer to no limit.)
    png_set_chunk_malloc_max(png, static_cast<png_alloc_size_t>(std::min<uint64_t>(
                                      uint64_t(source.size) * kMaxDeflateRatio + 4096, 64u << 20)));
    png_read_info(png, info);
    png_set_expand(png);  // palettes to RGB, grey below 8 bits to 8, transparency to alpha
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    header.width = png_get_image_width(png, info);
    header.height = png_get_image_height(png, info);
    header.channels = png_get_channels(png, info);
    header.bit_depth = png_get_bit_depth(png, info);
    header.row_bytes = png_get_rowbytes(png, info);
    return true;
}

bool read_rows(png_structp png, png_bytepp rows) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_read_image(png, rows);
    png_read_end(png, nullptr);
    return true;
}

}  // namespace

Image read_png(const std::string& file, const std::string& bytes, uint64_t max_values) {
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    if (bytes.size() < 8 || png_sig_cmp(data, 0, 8) != 0) {
        throw InputError(file, "", "not a PNG image: it does not begin with PNG's signature");
    }
    // libpng allocates a text chunk at the length its header claims before it reads it (and
    // this libpng does not hold that to its chunk limit): every chunk must fit in the file.
    for (size_t at = 8; at + 8 <= bytes.size();) {
        const uint64_t length = (uint64_t(data[at]) << 24) | (uint64_t(data[at + 1]) << 16) |
                                (uint64_t(data[at + 2]) << 8) | uint64_t(data[at + 3]);
        if (length + 12 > bytes.size() - at) {
            throw InputError(file, "byte " + std::to_string(at),
                             "the file ends inside a chunk that claims " + std::to_string(length) +
                                 " bytes (" + std::to_string(bytes.size() - at) + " are left)");
        }
        if (std::memcmp(data + at + 4, "IEND", 4) == 0) break;
        at += static_cast<size_t>(length) + 12;
    }
    PngSource source;
    source.data = data;
    source.size = bytes.size();
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &source.message, on_png_error,
                                             on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    struct Release {
        png_structp& png;
        png_infop& info;
        ~Release() {
            if (png) png_destroy_read_struct(&png, &info, nullptr);
        }
    } release{png, info};
    if (!info) throw std::bad_alloc();
    auto fail = [&]() {
        throw InputError(file, "", std::string("cannot read the image: ") + source.message.text);
    };
    PngHeader header;
    if (!read_header(png, info, source, header)) fail();
    const uint64_t values = uint64_t(header.width) * header.height * header.channels;
    if (values > max_values) {
        throw InputError(file, "",
                         too_many_values(header.width, header.height, header.channels, max_values));
    }
    if (header.channels < 1 || header.channels > 4 ||
        header.row_bytes != size_t(header.width) * header.channels * (header.bit_depth / 8)) {
        throw InputError(file, "", "cannot read the image: an unexpected pixel layout");
    }
    // Deflate packs at most 1032 bytes into one, so a file whose header claims more pixels
    // than that could hold is refused before its pixels are allocated.
    const uint64_t packed = (uint64_t(header.row_bytes) + 1) * header.height;
    if (packed / kMaxDeflateRatio > bytes.size()) {
        throw InputError(file, "",
                         "its header claims " + std::to_string(header.width) + " x " +
                             std::to_string(header.height) + " pixels, more than its " +
                             std::to_string(bytes.size()) + " bytes can hold");
    }
    std::vector<unsigned char> raw(header.row_bytes * header.height);
    std::vector<png_bytep> rows(header.height);
    for (png_uint_32 y = 0; y < header.height; ++y)
        rows[y] = raw.data() + size_t(y) * header.row_bytes;
    if (!read_rows(png, rows.data())) fail();

    static const std::vector<std::string> kNames[] = {
        {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
    Image image = make_image(static_cast<int>(header.width), static_cast<int>(header.height),
                             kNames[header.channels - 1]);
    if (header.bit_depth == 16) {
        for (size_t i = 0; i < image.pixels.size(); ++i)
            image.pixels[i] = float((raw[2 * i] << 8) | raw[2 * i + 1]) / 65535.0f;
    } else {
        for (size_t i = 0; i < image.pixels.size(); ++i)
            image.pixels[i] = float(raw[i]) / 255.0f;
    }
    return image;
}

}  // namespace hcrt::detail
