// TIFF and JPEG files through libtiff and libjpeg-turbo: the whole of libhcrt_tiff_jpeg.so,
// loaded on first use by core/image/image.cpp. The two load far faster than OpenImageIO (libtiff
// links libjpeg-turbo itself), so a render to TIFF or JPEG does not pay for OpenImageIO's
// load; it is a module of its own so that programs that write neither do not load them either
// (core/image/image_io_plugin.h). It writes only: other libraries' readers check what it writes.

#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <jpeglib.h>
#include <tiffio.h>

#include <jerror.h>  // after jpeglib.h, which it needs

#include "core/image/image_io_plugin.h"

namespace hcrt {
namespace {

// A file being written, part by part.
class OutputStream {
  public:
    virtual ~OutputStream() = default;
    // Writes a tile or the next band of whole rows, placed in the frame by its x and y.
    virtual bool write(const Image& part, std::string& error) = 0;
    // Ends the file; returns false and sets `error` when that fails.
    virtual bool finish(std::string& error) = 0;
};

// ---- TIFF: 16-bit sRGB-encoded RGB, deflate with the horizontal predictor, in strips or tiles.

// libtiff reports through handlers set per file: the first error is kept for the error line,
// and warnings are dropped (libtiff's default handlers print to stderr).
int on_tiff_error(TIFF*, void* user, const char* module, const char* format, va_list args) {
    auto* error = static_cast<std::string*>(user);
    if (!error->empty()) return 1;
    char text[240];
    std::vsnprintf(text, sizeof text, format, args);
    *error = module && *module ? std::string(module) + ": " + text : std::string(text);
    return 1;
}

int on_tiff_warning(TIFF*, void*, const char*, const char*, va_list) {
    return 1;
}

class TiffStream final : public OutputStream {
  public:
    TiffStream(const std::string& path, const Image& layout, int tile, std::string& error)
        : m_width(layout.width),
          m_height(layout.height),
          m_origin_x(layout.x),
          m_origin_y(layout.y),
          m_tile(tile) {
        TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
        if (!options) {
            error = "out of memory";
            return;
        }
        TIFFOpenOptionsSetErrorHandlerExtR(options, on_tiff_error, &m_error);
        TIFFOpenOptionsSetWarningHandlerExtR(options, on_tiff_warning, nullptr);
        errno = 0;
        m_tiff = TIFFOpenExt(path.c_str(), "w", options);
        TIFFOpenOptionsFree(options);
        if (!m_tiff) {
            error = errno != 0 ? std::strerror(errno) : m_error;
            return;
        }
        const bool ok =
            TIFFSetField(m_tiff, TIFFTAG_IMAGEWIDTH, uint32_t(m_width)) &&
            TIFFSetField(m_tiff, TIFFTAG_IMAGELENGTH, uint32_t(m_height)) &&
            TIFFSetField(m_tiff, TIFFTAG_SAMPLESPERPIXEL, uint16_t(3)) &&
            TIFFSetField(m_tiff, TIFFTAG_BITSPERSAMPLE, uint16_t(16)) &&
            TIFFSetField(m_tiff, TIFFTAG_SAMPLEFORMAT, uint16_t(SAMPLEFORMAT_UINT)) &&
            TIFFSetField(m_tiff, TIFFTAG_PHOTOMETRIC, uint16_t(PHOTOMETRIC_RGB)) &&
            TIFFSetField(m_tiff, TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG)) &&
            TIFFSetField(m_tiff, TIFFTAG_ORIENTATION, uint16_t(ORIENTATION_TOPLEFT)) &&
            TIFFSetField(m_tiff, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_ADOBE_DEFLATE)) &&
            TIFFSetField(m_tiff, TIFFTAG_PREDICTOR, uint16_t(PREDICTOR_HORIZONTAL)) &&
            TIFFSetField(m_tiff, TIFFTAG_SOFTWARE, "hcrt") &&
            (m_tile > 0
                 ? TIFFSetField(m_tiff, TIFFTAG_TILEWIDTH, uint32_t(m_tile)) &&
                       TIFFSetField(m_tiff, TIFFTAG_TILELENGTH, uint32_t(m_tile))
                 : TIFFSetField(m_tiff, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(m_tiff, 0)));
        if (!ok) error = m_error.empty() ? "cannot set up the TIFF header" : m_error;
    }
    ~TiffStream() override {
        if (m_tiff) TIFFClose(m_tiff);
    }
    bool opened() const { return m_tiff != nullptr; }

    bool write(const Image& part, std::string& error) override {
        const size_t nch = part.channels.size();
        // A tile is written whole, zero past the image's edge; a band row by row.
        const int row_pixels = m_tile > 0 ? m_tile : part.width;
        const int rows = m_tile > 0 ? m_tile : 1;
        std::vector<uint16_t> buffer(static_cast<size_t>(row_pixels) * rows * 3, 0);
        const auto encode = [&](int y, uint16_t* out) {
            const float* in = part.at(0, y);
            for (int x = 0; x < part.width; ++x) {
                for (int c = 0; c < 3; ++c) {
                    out[x * 3 + c] =
                        static_cast<uint16_t>(std::lround(65535.0f * srgb_encode(in[x * nch + c])));
                }
            }
        };
        const int x = part.x - m_origin_x, y = part.y - m_origin_y;
        if (m_tile > 0) {
            for (int r = 0; r < part.height; ++r)
                encode(r, &buffer[static_cast<size_t>(r) * m_tile * 3]);
            errno = 0;
            if (TIFFWriteTile(m_tiff, buffer.data(), uint32_t(x), uint32_t(y), 0, 0) < 0)
                return failed(error);
            return true;
        }
        for (int r = 0; r < part.height; ++r) {
            if (y + r != m_next_row) {
                error = "TIFF rows must come in order from the top";
                return false;
            }
            encode(r, buffer.data());
            errno = 0;
            if (TIFFWriteScanline(m_tiff, buffer.data(), uint32_t(y + r), 0) < 0)
                return failed(error);
            ++m_next_row;
        }
        return true;
    }

    bool finish(std::string& error) override {
        if (m_tile == 0 && m_next_row != m_height) {
            error = "the TIFF has " + std::to_string(m_next_row) + " of its " +
                    std::to_string(m_height) + " rows";
            return false;
        }
        // TIFFFlush writes the last strip and the directory, and says whether that worked;
        // TIFFClose says nothing.
        errno = 0;
        const bool ok = TIFFFlush(m_tiff) == 1;
        TIFFClose(m_tiff);
        m_tiff = nullptr;
        return ok || failed(error);
    }

  private:
    // libtiff's message says where writing failed; errno, when set, says why.
    bool failed(std::string& error) const {
        const int why = errno;
        error = m_error.empty() ? "libtiff could not write the file" : m_error;
        if (why != 0) error += std::string(": ") + std::strerror(why);
        return false;
    }

    TIFF* m_tiff = nullptr;
    int m_width, m_height, m_origin_x, m_origin_y, m_tile;
    int m_next_row = 0;
    std::string m_error;  // libtiff's first error
};

// ---- JPEG: 8-bit sRGB, quality 95, no chroma subsampling, rows from the top.

// libjpeg reports an error by calling error_exit, which must not return: it jumps back to the
// setjmp() of the call that failed. Each such call sits in a small function whose frame holds
// nothing with a destructor, so the jump skips no C++ cleanup.
struct JpegErrors {
    jpeg_error_mgr manager;
    std::jmp_buf jump;
    char text[JMSG_LENGTH_MAX + 80] = "";
};

[[noreturn]] void on_jpeg_error(j_common_ptr info) {
    auto* errors = reinterpret_cast<JpegErrors*>(info->err);
    if (errors->manager.msg_code == JERR_FILE_WRITE) {
        std::snprintf(errors->text, sizeof errors->text, "%s", std::strerror(errno));
    } else {
        (*errors->manager.format_message)(info, errors->text);
    }
    std::longjmp(errors->jump, 1);
}

// Warnings (none arise in writing) do not stop it.
void on_jpeg_message(j_common_ptr, int) {}

bool begin_jpeg(jpeg_compress_struct* info, JpegErrors* errors, std::FILE* file, int width,
                int height) {
    if (setjmp(errors->jump)) return false;
    jpeg_create_compress(info);
    jpeg_stdio_dest(info, file);
    info->image_width = static_cast<JDIMENSION>(width);
    info->image_height = static_cast<JDIMENSION>(height);
    info->input_components = 3;
    info->in_color_space = JCS_RGB;
    jpeg_set_defaults(info);
    jpeg_set_quality(info, 95, TRUE);
    // 4:4:4: no chroma subsampling, which would blur coloured shadow edges.
    for (int c = 0; c < info->num_components; ++c) {
        info->comp_info[c].h_samp_factor = 1;
        info->comp_info[c].v_samp_factor = 1;
    }
    jpeg_start_compress(info, TRUE);
    return true;
}

bool write_jpeg_row(jpeg_compress_struct* info, JpegErrors* errors, unsigned char* row) {
    if (setjmp(errors->jump)) return false;
    JSAMPROW rows[1] = {row};
    jpeg_write_scanlines(info, rows, 1);
    return true;
}

bool end_jpeg(jpeg_compress_struct* info, JpegErrors* errors) {
    if (setjmp(errors->jump)) return false;
    jpeg_finish_compress(info);
    return true;
}

class JpegStream final : public OutputStream {
  public:
    JpegStream(const std::string& path, const Image& layout, std::string& error)
        : m_width(layout.width),
          m_height(layout.height),
          m_origin_y(layout.y),
          m_row(static_cast<size_t>(layout.width) * 3) {
        m_file = std::fopen(path.c_str(), "wb");
        if (!m_file) {
            error = std::strerror(errno);
            return;
        }
        m_info.err = jpeg_std_error(&m_errors.manager);
        m_errors.manager.error_exit = on_jpeg_error;
        m_errors.manager.emit_message = on_jpeg_message;
        m_created = true;
        m_ok = begin_jpeg(&m_info, &m_errors, m_file, m_width, m_height);
        if (!m_ok) error = m_errors.text;
    }
    ~JpegStream() override {
        if (m_created) jpeg_destroy_compress(&m_info);
        if (m_file) std::fclose(m_file);
    }
    bool opened() const { return m_ok; }

    bool write(const Image& part, std::string& error) override {
        const size_t nch = part.channels.size();
        for (int r = 0; r < part.height; ++r) {
            if (part.y - m_origin_y + r != m_next_row || m_next_row >= m_height) {
                error = "JPEG rows must come in order from the top";
                return false;
            }
            const float* in = part.at(0, r);
            for (int x = 0; x < m_width; ++x) {
                for (int c = 0; c < 3; ++c)
                    m_row[static_cast<size_t>(x) * 3 + c] = srgb_byte(in[x * nch + c]);
            }
            if (!write_jpeg_row(&m_info, &m_errors, m_row.data())) {
                error = m_errors.text;
                return false;
            }
            ++m_next_row;
        }
        return true;
    }

    bool finish(std::string& error) override {
        if (m_next_row != m_height) {
            error = "the JPEG has " + std::to_string(m_next_row) + " of its " +
                    std::to_string(m_height) + " rows";
            return false;
        }
        if (!end_jpeg(&m_info, &m_errors)) {
            error = m_errors.text;
            return false;
        }
        const bool closed = std::fclose(m_file) == 0;
        m_file = nullptr;
        if (!closed) error = std::strerror(errno);
        return closed;
    }

  private:
    std::FILE* m_file = nullptr;
    jpeg_compress_struct m_info{};
    JpegErrors m_errors;
    bool m_created = false, m_ok = false;
    int m_width, m_height, m_origin_y;
    int m_next_row = 0;
    std::vector<unsigned char> m_row;
};

void* open_tiff_jpeg(const std::string& path, const Image& layout, ImageFormat format, int tile,
                     std::string& error) {
    if (format == ImageFormat::tif) {
        auto stream = std::make_unique<TiffStream>(path, layout, tile, error);
        return stream->opened() && error.empty() ? stream.release() : nullptr;
    }
    if (format == ImageFormat::jpg) {
        auto stream = std::make_unique<JpegStream>(path, layout, error);
        return stream->opened() ? stream.release() : nullptr;
    }
    error = "libhcrt_tiff_jpeg.so writes TIFF and JPEG only";
    return nullptr;
}

bool write_part_tiff_jpeg(void* stream, const Image& part, std::string& error) {
    return static_cast<OutputStream*>(stream)->write(part, error);
}

bool close_tiff_jpeg(void* handle, bool keep, std::string& error) {
    std::unique_ptr<OutputStream> stream(static_cast<OutputStream*>(handle));
    return !keep || stream->finish(error);
}

const detail::ImageIoPlugin kPlugin{detail::kImageIoPluginVersion, &open_tiff_jpeg,
                                    &write_part_tiff_jpeg, &close_tiff_jpeg, nullptr};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::ImageIoPlugin*
hcrt_image_io_plugin() {
    return &hcrt::kPlugin;
}
