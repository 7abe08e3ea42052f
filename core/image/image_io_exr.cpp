// EXR files through OpenEXR: the whole of libhcrt_exr.so, loaded on first use by
// core/image/image.cpp. OpenEXR (the library OpenImageIO writes EXR with) loads far faster than
// OpenImageIO, so an EXR render does not pay for OpenImageIO's load; it is a module of its own so
// that programs that write no EXR do not load it either (core/image/image_io_plugin.h).

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfTiledOutputFile.h>

#include "core/image/image_io_plugin.h"

namespace hcrt {
namespace {

// The file under OpenEXR's writer. Its destructors write the offset tables and cannot report
// a failure, so every failed write is kept here and reported by close_exr().
class FileSink : public Imf::OStream {
  public:
    explicit FileSink(const std::string& path)
        : Imf::OStream(path.c_str()), m_file(std::fopen(path.c_str(), "wb")) {
        if (!m_file) m_error = std::strerror(errno);
    }
    ~FileSink() override {
        if (m_file) std::fclose(m_file);
    }
    bool opened() const { return m_file != nullptr; }
    void write(const char c[], int n) override {
        if (m_error.empty() && std::fwrite(c, 1, static_cast<size_t>(n), m_file) != size_t(n))
            m_error = std::strerror(errno);
        if (!m_error.empty()) throw std::runtime_error(m_error);
    }
    uint64_t tellp() override { return static_cast<uint64_t>(::ftello(m_file)); }
    void seekp(uint64_t pos) override {
        if (::fseeko(m_file, static_cast<off_t>(pos), SEEK_SET) != 0 && m_error.empty())
            m_error = std::strerror(errno);
    }
    // Closes the file; returns the first failure since it was opened, or "".
    std::string close() {
        if (m_file && std::fclose(m_file) != 0 && m_error.empty()) m_error = std::strerror(errno);
        m_file = nullptr;
        return m_error;
    }

  private:
    std::FILE* m_file;
    std::string m_error;
};

// An EXR being written, part by part: scanlines in bands from the top, or tiles.
struct ExrStream {
    explicit ExrStream(const std::string& path) : sink(path) {}
    FileSink sink;
    std::optional<Imf::OutputFile> scanlines;
    std::optional<Imf::TiledOutputFile> tiles;
    std::vector<uint32_t> ids;  // a part's uint32 ID channels, converted from float
};

// The header for `layout`: the crop is the data window inside the whole frame, the display
// window. Every channel is float but the integer IDs, stored as uint32 so that they are exact.
Imf::Header header_for(const Image& layout, int tile) {
    const int full_w = layout.full_width > 0 ? layout.full_width : layout.x + layout.width;
    const int full_h = layout.full_height > 0 ? layout.full_height : layout.y + layout.height;
    const Imath::Box2i display(Imath::V2i(0, 0), Imath::V2i(full_w - 1, full_h - 1));
    const Imath::Box2i data(Imath::V2i(layout.x, layout.y),
                            Imath::V2i(layout.x + layout.width - 1, layout.y + layout.height - 1));
    Imf::Header header(display, data, 1.0f, Imath::V2f(0, 0), 1.0f, Imf::INCREASING_Y,
                       Imf::ZIP_COMPRESSION);
    for (const std::string& c : layout.channels)
        header.channels().insert(c, Imf::Channel(is_id_channel(c) ? Imf::UINT : Imf::FLOAT));
    if (tile > 0) header.setTileDescription(Imf::TileDescription(tile, tile, Imf::ONE_LEVEL));
    header.insert("software", Imf::StringAttribute("hcrt"));
    return header;
}

void* open_exr(const std::string& path, const Image& layout, ImageFormat format, int tile,
               std::string& error) {
    if (format != ImageFormat::exr) {
        error = "libhcrt_exr.so writes EXR only";
        return nullptr;
    }
    try {
        auto stream = std::make_unique<ExrStream>(path);
        if (!stream->sink.opened()) {
            error = stream->sink.close();
            return nullptr;
        }
        const Imf::Header header = header_for(layout, tile);
        if (tile > 0)
            stream->tiles.emplace(stream->sink, header);
        else
            stream->scanlines.emplace(stream->sink, header);
        return stream.release();
    } catch (const std::exception& e) {
        error = e.what();
        return nullptr;
    }
}

// Writes `part` (a tile, or the next band of whole rows) where it lies in the frame.
bool write_exr_part(void* handle, const Image& part, std::string& error) {
    auto* stream = static_cast<ExrStream*>(handle);
    try {
        const size_t nch = part.channels.size();
        const size_t count = static_cast<size_t>(part.width) * part.height;
        const Imath::V2i origin(part.x, part.y);
        Imf::FrameBuffer frame;
        stream->ids.clear();
        for (size_t c = 0; c < nch; ++c) {
            if (is_id_channel(part.channels[c])) stream->ids.resize(count * nch);
        }
        for (size_t c = 0; c < nch; ++c) {
            const std::string& name = part.channels[c];
            if (is_id_channel(name)) {
                for (size_t i = 0; i < count; ++i)
                    stream->ids[i * nch + c] = static_cast<uint32_t>(part.pixels[i * nch + c]);
                frame.insert(name, Imf::Slice::Make(Imf::UINT, &stream->ids[c], origin, part.width,
                                                    part.height, nch * sizeof(uint32_t)));
            } else {
                frame.insert(name, Imf::Slice::Make(Imf::FLOAT, &part.pixels[c], origin, part.width,
                                                    part.height, nch * sizeof(float)));
            }
        }
        if (stream->tiles) {
            Imf::TiledOutputFile& file = *stream->tiles;
            file.setFrameBuffer(frame);
            const Imath::Box2i& data = file.header().dataWindow();
            const int tw = static_cast<int>(file.tileXSize()),
                      th = static_cast<int>(file.tileYSize());
            // Parts lie on the tile grid, which starts at the data window's corner.
            file.writeTiles((part.x - data.min.x) / tw, (part.x + part.width - 1 - data.min.x) / tw,
                            (part.y - data.min.y) / th,
                            (part.y + part.height - 1 - data.min.y) / th);
        } else {
            Imf::OutputFile& file = *stream->scanlines;
            if (file.currentScanLine() != part.y) {
                error = "a band of rows came out of order";
                return false;
            }
            file.setFrameBuffer(frame);
            file.writePixels(part.height);
        }
        return true;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
}

// Closes the file (the writer's destructor writes the offset table) and frees the stream; an
// abandoned file is removed by the caller.
bool close_exr(void* handle, bool keep, std::string& error) {
    std::unique_ptr<ExrStream> stream(static_cast<ExrStream*>(handle));
    stream->tiles.reset();
    stream->scanlines.reset();
    error = stream->sink.close();
    return !keep || error.empty();
}

// The bytes OpenEXR reads for a value of a fixed-size type whatever its attribute's size says
// (0 for the types whose reader takes the size: strings, vectors, opaque values).
int fixed_value_bytes(const std::string& type) {
    static const std::pair<const char*, int> kFixed[] = {
        {"box2i", 16},    {"box2f", 16},   {"v2i", 8},
        {"v2f", 8},       {"v2d", 16},     {"v3i", 12},
        {"v3f", 12},      {"v3d", 24},     {"float", 4},
        {"double", 8},    {"int", 4},      {"compression", 1},
        {"lineOrder", 1}, {"envmap", 1},   {"deepImageState", 1},
        {"m33f", 36},     {"m33d", 72},    {"m44f", 64},
        {"m44d", 128},    {"rational", 8}, {"chromaticities", 32},
        {"keycode", 28},  {"timecode", 8}, {"tiledesc", 9},
    };
    for (const auto& [name, bytes] : kFixed) {
        if (type == name) return bytes;
    }
    return 0;
}

// What one header says of the buffers OpenEXR allocates when it opens the file, before any
// pixel is read: its data window, channels, compression and tiles.
struct HeaderSizes {
    long long width = 0, height = 0, channels = 0, tile_width = 0, tile_height = 0;
    int compression = 0;

    // Reads the value of attribute `name` at the file's position, where it is one of these.
    void read(const std::string& name, const std::string& type, std::FILE* f) {
        int32_t v[4] = {};
        if (name == "dataWindow" && type == "box2i" && std::fread(v, 4, 4, f) == 4) {
            width = std::max<long long>(0, (long long)v[2] - v[0] + 1);
            height = std::max<long long>(0, (long long)v[3] - v[1] + 1);
        } else if (name == "tiles" && type == "tiledesc" && std::fread(v, 4, 2, f) == 2) {
            tile_width = uint32_t(v[0]);
            tile_height = uint32_t(v[1]);
        } else if (name == "compression" && type == "compression") {
            compression = std::fgetc(f);
        }
    }
    // Whether its buffers hold at most `max_values` values (or 2^24, which any machine
    // holds): a compressor holds a block of rows (up to 256 for DWAB) of the data window's
    // width, a tile its own size, whatever the image's height. (read_exr() then holds the
    // image itself to `max_values`.)
    bool fit(uint64_t max_values, std::string& error) const {
        static const int kBlockRows[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
        const long long block = compression >= 0 && compression < 10 ? kBlockRows[compression] : 1;
        const double w = double(std::max(width, tile_width));
        const double h = double(std::max({height, tile_height, block}));
        const double c = double(std::max<long long>(channels, 1));
        if (w * h * c <= std::max(double(max_values), double(1 << 24))) return true;
        error =
            detail::too_many_values(std::max(width, tile_width),
                                    std::max({height, tile_height, block}), channels, max_values);
        return false;
    }
};

// OpenEXR allocates an attribute's value at the size the header claims before reading it, so
// a header of a few bytes could ask for gigabytes: every attribute of every header must fit in
// the file. And OpenEXR reads some values by their own layout, not by the size the attribute
// declares (a channel list up to its empty name, a preview's width x height pixels, a box's
// 16 bytes): where the two differ, OpenEXR would read on from another place than this walk,
// into bytes never checked, so each such value must take exactly its declared size. (Walks
// the headers as the format lays them out: the magic number and version, then per header
// attributes of a name, a type name, a size and the value, ended by an empty name; a
// multi-part file's headers end with one more.) Other damage is left to OpenEXR.
bool headers_fit(const std::string& path, uint64_t max_values, std::string& error) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
        error = std::strerror(errno);
        return false;
    }
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> closing(f, &std::fclose);
    if (std::fseek(f, 0, SEEK_END) != 0) return true;
    const long long file_size = ::ftello(f);
    std::rewind(f);
    unsigned char head[8];
    if (std::fread(head, 1, 8, f) != 8 || head[0] != 0x76 || head[1] != 0x2f || head[2] != 0x31 ||
        head[3] != 0x01)
        return true;  // not an EXR: OpenEXR says so
    const bool multipart = (head[5] & 0x10) != 0;
    HeaderSizes sizes;
    auto read_name = [&](std::string& out) {
        out.clear();
        for (int c; (c = std::fgetc(f)) != 0;) {
            if (c == EOF || out.size() >= 255) return false;
            out += static_cast<char>(c);
        }
        return true;
    };
    auto read_u32 = [&](uint32_t& v) {
        unsigned char b[4];
        if (std::fread(b, 1, 4, f) != 4) return false;
        v = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
        return true;
    };
    // The bytes OpenEXR reads for the value at the file's position, or -1 where it cannot
    // tell (cut short: OpenEXR says so), leaving the position anywhere.
    auto value_bytes = [&](const std::string& type, long long declared) -> long long {
        if (const int fixed = fixed_value_bytes(type)) return fixed;
        const long long at = ::ftello(f);
        if (type == "chlist") {
            // Channels of a name and 16 bytes each, up to an empty name.
            for (std::string name;; ++sizes.channels) {
                if (!read_name(name)) return -1;
                if (name.empty()) return ::ftello(f) - at;
                if (std::fseek(f, 16, SEEK_CUR) != 0) return -1;
            }
        }
        if (type == "preview") {
            uint32_t w = 0, h = 0;
            if (!read_u32(w) || !read_u32(h)) return -1;
            // Past the file's size is as wrong as any other size, and cannot overflow.
            if (w != 0 && h > uint64_t(file_size) / w) return file_size + 1;
            return 8 + 4 * (long long)w * h;
        }
        if (type == "stringvector") {
            // Strings of a length and its bytes, read while the declared size lasts: each is
            // allocated at its length, which must lie within it.
            long long read = 0;
            while (read < declared) {
                uint32_t length = 0;
                if (!read_u32(length)) return -1;
                read += 4;
                if (static_cast<int32_t>(length) < 0 || read + length > declared)
                    return read + length;
                if (std::fseek(f, length, SEEK_CUR) != 0) return -1;
                read += length;
            }
            return read;
        }
        return declared;
    };
    bool header_ended = false;
    for (std::string name, type;;) {
        if (!read_name(name)) return true;  // cut short or malformed: OpenEXR says so
        if (name.empty()) {
            if (header_ended) return true;
            if (!sizes.fit(max_values, error)) return false;
            if (!multipart) return true;
            sizes = HeaderSizes{};
            header_ended = true;
            continue;
        }
        header_ended = false;
        uint32_t raw = 0;
        if (!read_name(type) || !read_u32(raw)) return true;
        const int32_t size = static_cast<int32_t>(raw);
        const long long at = ::ftello(f);
        if (size < 0 || at + size > file_size) {
            error = "its header's attribute '" + name + "' claims " + std::to_string(size) +
                    " bytes, but the file has " + std::to_string(file_size - at) + " left";
            return false;
        }
        const long long takes = value_bytes(type, size);
        if (takes >= 0 && takes != size) {
            error = "its header's attribute '" + name + "' (" + type + ") declares " +
                    std::to_string(size) + " bytes, but its value takes " + std::to_string(takes);
            return false;
        }
        if (std::fseek(f, at, SEEK_SET) != 0) return true;
        sizes.read(name, type, f);
        if (std::fseek(f, at + size, SEEK_SET) != 0) return true;
    }
}

bool read_exr(const std::string& path, uint64_t max_values, Image& image, std::string& error) {
    if (!headers_fit(path, max_values, error)) return false;
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        const Imath::Box2i data = header.dataWindow(), display = header.displayWindow();
        const int64_t w = int64_t(data.max.x) - data.min.x + 1;
        const int64_t h = int64_t(data.max.y) - data.min.y + 1;
        std::vector<std::string> names;
        std::vector<Imf::PixelType> types;
        for (auto c = header.channels().begin(); c != header.channels().end(); ++c) {
            names.push_back(c.name());
            types.push_back(c.channel().type);
        }
        // Sizes come from the header: checked before anything is allocated for them.
        const uint64_t values = w > 0 && h > 0 ? uint64_t(w) * uint64_t(h) * names.size() : 0;
        if (w <= 0 || h <= 0 || names.empty()) {
            error = "its header claims an empty image (" + std::to_string(w) + " x " +
                    std::to_string(h) + " pixels of " + std::to_string(names.size()) + " channels)";
            return false;
        }
        if (values > max_values) {
            error = detail::too_many_values(w, h, static_cast<long long>(names.size()), max_values);
            return false;
        }
        // R, G, B and A first, then the others in the file's (alphabetical) order.
        std::vector<size_t> order(names.size());
        for (size_t i = 0; i < order.size(); ++i)
            order[i] = i;
        auto rank = [&](size_t i) {
            static const char* const kFirst[] = {"R", "G", "B", "A"};
            for (int k = 0; k < 4; ++k) {
                if (names[i] == kFirst[k]) return k;
            }
            return 4;
        };
        std::stable_sort(order.begin(), order.end(),
                         [&](size_t a, size_t b) { return rank(a) < rank(b); });
        const size_t nch = names.size();
        image.width = static_cast<int>(w);
        image.height = static_cast<int>(h);
        image.x = data.min.x - display.min.x;
        image.y = data.min.y - display.min.y;
        image.full_width = display.max.x - display.min.x + 1;
        image.full_height = display.max.y - display.min.y + 1;
        image.channels.clear();
        for (size_t k : order)
            image.channels.push_back(names[k]);
        image.pixels.assign(static_cast<size_t>(values), 0.0f);
        std::vector<uint32_t> ids;
        Imf::FrameBuffer frame;
        for (size_t c = 0; c < nch; ++c) {
            const size_t k = order[c];
            if (types[k] == Imf::UINT) {
                if (ids.empty()) ids.assign(static_cast<size_t>(values), 0);
                frame.insert(names[k],
                             Imf::Slice::Make(Imf::UINT, &ids[c], data, nch * sizeof(uint32_t)));
            } else {
                // HALF is converted to float by OpenEXR.
                frame.insert(names[k], Imf::Slice::Make(Imf::FLOAT, &image.pixels[c], data,
                                                        nch * sizeof(float)));
            }
        }
        file.setFrameBuffer(frame);
        file.readPixels(data.min.y, data.max.y);
        for (size_t c = 0; c < nch; ++c) {
            if (types[order[c]] != Imf::UINT) continue;
            for (size_t i = c; i < image.pixels.size(); i += nch)
                image.pixels[i] = static_cast<float>(ids[i]);
        }
        return true;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
}

const detail::ImageIoPlugin kPlugin{detail::kImageIoPluginVersion, &open_exr, &write_exr_part,
                                    &close_exr, &read_exr};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::ImageIoPlugin*
hcrt_image_io_plugin() {
    return &hcrt::kPlugin;
}
