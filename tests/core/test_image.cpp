#include <doctest/doctest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/file_read.h"
#include "core/image/image.h"

using namespace hcrt;
namespace fs = std::filesystem;

namespace {

// One folder per process (CTest runs the test cases in parallel), removed when it exits.
struct TempFolder {
    fs::path path = fs::temp_directory_path() / ("hcrt_test_image_" + std::to_string(::getpid()));
    TempFolder() { fs::create_directories(path); }
    ~TempFolder() {
        std::error_code ignored;
        fs::remove_all(path, ignored);
    }
};

fs::path temp_folder() {
    static const TempFolder folder;
    return folder.path;
}

Image gradient() {
    Image img = make_image(8, 4, {"R", "G", "B", "polygonID", "Z"});
    for (int y = 0; y < 4; ++y) {
        for (int x = 0; x < 8; ++x) {
            float* p = img.at(x, y);
            p[0] = x / 7.0f;
            p[1] = y / 3.0f;
            p[2] = 2.5f;
            p[3] = static_cast<float>(x * 100000 + y);
            p[4] = 1.0f + x;
        }
    }
    return img;
}

}  // namespace

TEST_CASE("EXR keeps every channel exactly, IDs included") {
    const fs::path path = temp_folder() / "roundtrip.exr";
    const Image img = gradient();
    write_image(path, img);
    const Image back = read_image(path);
    REQUIRE(back.width == 8);
    REQUIRE(back.channel_count() == img.channel_count());
    // OpenEXR stores channels by name; compare each by name.
    for (int c = 0; c < img.channel_count(); ++c) {
        const int b = back.channel_index(img.channels[c]);
        REQUIRE(b >= 0);
        for (int y = 0; y < 4; ++y) {
            for (int x = 0; x < 8; ++x)
                CHECK(back.at(x, y)[b] == img.at(x, y)[c]);
        }
    }
}

TEST_CASE("an image larger than the read limit is refused before it is read") {
    // gradient() is 8 x 4 pixels: 160 values with its 5 channels in EXR, 96 in PNG and PFM.
    for (const auto& [name, values] :
         {std::pair{"limit.exr", 160}, std::pair{"limit.png", 96}, std::pair{"limit.pfm", 96}}) {
        CAPTURE(name);
        const fs::path path = temp_folder() / name;
        write_image(path, gradient());
        CHECK(read_image(path, values).width == 8);
        CHECK_THROWS_WITH_AS(read_image(path, values - 1),
                             doctest::Contains("claims 8 x 4 pixels of"), InputError);
        CHECK_THROWS_WITH_AS(read_image(path, values - 1),
                             doctest::Contains((std::to_string(values - 1) + " values").c_str()),
                             InputError);
    }
}

TEST_CASE("a cut EXR is refused with the file's name") {
    const fs::path path = temp_folder() / "whole.exr";
    write_image(path, gradient());
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const fs::path cut = temp_folder() / "cut.exr";
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    CHECK_THROWS_WITH_AS(read_image(cut), doctest::Contains("cut.exr: cannot read the image"),
                         InputError);
    std::ofstream(cut, std::ios::binary) << "not an EXR";
    CHECK_THROWS_WITH_AS(read_image(cut), doctest::Contains("cut.exr: cannot read the image"),
                         InputError);
    // An attribute that claims 1.6 GB in a file of a few kB (a fuzzer's finding: OpenEXR would
    // allocate it before reading it), put first in the header.
    const std::string attribute = std::string("zz\0opaque\0", 10) + std::string("\0\0\0\x60", 4);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, 8) + attribute + bytes.substr(8);
    CHECK_THROWS_WITH_AS(read_image(cut),
                         doctest::Contains("cut.exr: cannot read the image: its header's attribute "
                                           "'zz' claims 1610612736 bytes"),
                         InputError);
    // A channel list whose declared size runs 16 bytes past its end (a fuzzer's finding):
    // OpenEXR reads the list up to its empty name, then the next attribute from there, where
    // an unchecked size of 1.6 GB lay. And a preview of 60000 x 60000 pixels in 8 bytes.
    const std::string chlist("channels\0chlist\0", 16);
    const size_t at = bytes.find(chlist);
    REQUIRE(at != std::string::npos);
    std::string longer = bytes;
    const size_t size_at = at + chlist.size();
    uint32_t size = 0;
    std::memcpy(&size, longer.data() + size_at, 4);
    const uint32_t grown = size + 16;
    std::memcpy(longer.data() + size_at, &grown, 4);
    longer.insert(size_at + 4 + size, std::string(16, '\x7f'));
    std::ofstream(cut, std::ios::binary) << longer;
    const std::string expected = "its header's attribute 'channels' (chlist) declares " +
                                 std::to_string(grown) + " bytes, but its value takes " +
                                 std::to_string(size);
    CHECK_THROWS_WITH_AS(read_image(cut), doctest::Contains(expected.c_str()), InputError);
    const std::string preview = std::string("pv\0preview\0", 11) + std::string("\x08\0\0\0", 4) +
                                std::string("\x60\xea\0\0\x60\xea\0\0", 8);
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, 8) + preview + bytes.substr(8);
    CHECK_THROWS_WITH_AS(read_image(cut),
                         doctest::Contains("'pv' (preview) declares 8 bytes, but its value takes"),
                         InputError);
    // One row 300,000 pixels wide, DWAB-compressed (a fuzzer's finding): OpenEXR's
    // decompressor holds 256 rows of it, 384 million values, before it reads a pixel.
    std::string wide = bytes;
    const std::string window("dataWindow\0box2i\0", 17), method("compression\0compression\0", 24);
    const size_t window_at = wide.find(window), method_at = wide.find(method);
    REQUIRE(window_at != std::string::npos);
    REQUIRE(method_at != std::string::npos);
    int32_t box[4];
    std::memcpy(box, wide.data() + window_at + window.size() + 4, sizeof box);
    box[2] = box[0] + 299999;
    box[3] = box[1];
    std::memcpy(wide.data() + window_at + window.size() + 4, box, sizeof box);
    wide[method_at + method.size() + 4] = 9;  // DWAB
    std::ofstream(cut, std::ios::binary) << wide;
    CHECK_THROWS_WITH_AS(read_image(cut, uint64_t{1} << 26),
                         doctest::Contains("its header claims 300000 x 256 pixels of 5 channels"),
                         InputError);
}

TEST_CASE("PNG is clipped and sRGB encoded") {
    const fs::path path = temp_folder() / "roundtrip.png";
    write_image(path, gradient());
    const Image back = read_image(path);
    REQUIRE(back.channel_count() == 3);
    CHECK(back.at(7, 0)[0] == doctest::Approx(1.0));
    CHECK(back.at(0, 0)[2] == doctest::Approx(1.0));  // 2.5 clipped
    // 0.5 linear encodes to about 0.735 in sRGB.
    CHECK(srgb_encode(0.5f) == doctest::Approx(0.7354).epsilon(1e-3));
    CHECK(srgb_encode(-1.0f) == 0.0f);
}

namespace {

// A PNG file assembled here, independently of libpng: the signature, then chunks (length,
// type, data, CRC-32 of type and data), the rows (each led by its filter byte) deflated by zlib
// into one IDAT.
struct PngChunk {
    std::string type, data;
};

std::string be32(uint32_t v) {
    return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

std::string png_file(const std::vector<PngChunk>& chunks) {
    std::string out = "\x89PNG\r\n\x1a\n";
    for (const PngChunk& c : chunks) {
        const std::string body = c.type + c.data;
        out += be32(static_cast<uint32_t>(c.data.size())) + body;
        out += be32(static_cast<uint32_t>(
            crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size()))));
    }
    return out;
}

std::string deflated(const std::string& raw) {
    uLongf size = compressBound(raw.size());
    std::string out(size, '\0');
    REQUIRE(compress(reinterpret_cast<Bytef*>(out.data()), &size,
                     reinterpret_cast<const Bytef*>(raw.data()), raw.size()) == Z_OK);
    out.resize(size);
    return out;
}

// IHDR for `width` x `height`, `depth` bits, colour type `type`, interlaced or not.
PngChunk png_header(uint32_t width, uint32_t height, int depth, int type, bool adam7 = false) {
    return {"IHDR", be32(width) + be32(height) + char(depth) + char(type) + '\0' + '\0' +
                        char(adam7 ? 1 : 0)};
}

std::string png_with_rows(const PngChunk& header, const std::string& rows) {
    return png_file({header, {"IDAT", deflated(rows)}, {"IEND", ""}});
}

fs::path write_bytes(const std::string& name, const std::string& bytes) {
    const fs::path path = temp_folder() / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

}  // namespace

TEST_CASE("PNG files of every colour type and depth read as their stored values") {
    SUBCASE("grey, 8 bits") {
        const Image g = read_image(write_bytes(
            "grey.png", png_with_rows(png_header(2, 2, 8, 0),
                                      std::string("\0\0\x33", 3) + std::string("\0\x66\xff", 3))));
        REQUIRE(g.channels == std::vector<std::string>{"Y"});
        CHECK(g.at(0, 0)[0] == 0.0f);
        CHECK(g.at(1, 0)[0] == 51.0f / 255.0f);
        CHECK(g.at(0, 1)[0] == 102.0f / 255.0f);
        CHECK(g.at(1, 1)[0] == 1.0f);
    }
    SUBCASE("RGB, 16 bits, big-endian") {
        const Image c = read_image(write_bytes(
            "deep.png",
            png_with_rows(png_header(1, 1, 16, 2), std::string("\0\xff\xff\x80\x00\x00\x01", 7))));
        REQUIRE(c.channel_count() == 3);
        CHECK(c.at(0, 0)[0] == 1.0f);
        CHECK(c.at(0, 0)[1] == 32768.0f / 65535.0f);
        CHECK(c.at(0, 0)[2] == 1.0f / 65535.0f);
    }
    SUBCASE("a 1-bit palette with transparency expands to RGBA") {
        const std::string bytes =
            png_file({png_header(2, 1, 1, 3),
                      {"PLTE", std::string("\xff\0\0\0\0\xff", 6)},
                      {"tRNS", std::string("\x80", 1)},
                      {"IDAT", deflated(std::string("\0\x40", 2))},  // indices 0, 1
                      {"IEND", ""}});
        const Image p = read_image(write_bytes("palette.png", bytes));
        REQUIRE(p.channels == std::vector<std::string>{"R", "G", "B", "A"});
        CHECK(p.at(0, 0)[0] == 1.0f);
        CHECK(p.at(0, 0)[3] == 128.0f / 255.0f);
        CHECK(p.at(1, 0)[2] == 1.0f);
        CHECK(p.at(1, 0)[3] == 1.0f);
    }
    SUBCASE("Adam7 interlacing") {
        // 2 x 2 grey: pass 1 holds (0, 0), pass 6 holds (1, 0), pass 7 the second row.
        const std::string passes =
            std::string("\0\x0a", 2) + std::string("\0\x14", 2) + std::string("\0\x1e\x28", 3);
        const Image i = read_image(
            write_bytes("adam7.png", png_with_rows(png_header(2, 2, 8, 0, true), passes)));
        CHECK(i.at(0, 0)[0] == 10.0f / 255.0f);
        CHECK(i.at(1, 0)[0] == 20.0f / 255.0f);
        CHECK(i.at(0, 1)[0] == 30.0f / 255.0f);
        CHECK(i.at(1, 1)[0] == 40.0f / 255.0f);
    }
}

TEST_CASE("bad PNG files are refused with the file's name") {
    const std::string good =
        png_with_rows(png_header(2, 1, 8, 2), std::string("\0\1\2\3\4\5\6", 7));
    CHECK(read_image(write_bytes("good.png", good)).at(1, 0)[2] == 6.0f / 255.0f);
    CHECK_THROWS_WITH_AS(read_image(write_bytes("text.png", "PF\n1 1\n-1\n")),
                         doctest::Contains("text.png: not a PNG image"), InputError);
    CHECK_THROWS_WITH_AS(read_image(write_bytes("cut.png", good.substr(0, good.size() - 20))),
                         doctest::Contains("cut.png: byte 33: the file ends inside a chunk"),
                         InputError);
    // A text chunk that claims 1.9 GB in a file of about 150 bytes (a fuzzer's finding: libpng
    // would allocate the chunk before reading it).
    const std::string text = png_file({png_header(2, 1, 8, 2), {"tEXt", std::string("a\0b", 3)}});
    const std::string claims = text + be32(1879048205) + "tEXt" + std::string(100, 'x');
    CHECK_THROWS_WITH_AS(read_image(write_bytes("claims.png", claims)),
                         doctest::Contains("claims.png: byte 48: the file ends inside a chunk "
                                           "that claims 1879048205 bytes"),
                         InputError);
    std::string bad_crc = good;
    bad_crc[29] ^= 1;  // the IHDR chunk's CRC
    CHECK_THROWS_WITH_AS(read_image(write_bytes("crc.png", bad_crc)),
                         doctest::Contains("crc.png: cannot read the image"), InputError);
    // 20000 x 20000 RGB would take 1.2 GB of rows: not from a file of a few dozen bytes.
    const std::string bomb = png_file(
        {png_header(20000, 20000, 8, 2), {"IDAT", deflated(std::string(5, '\0'))}, {"IEND", ""}});
    CHECK_THROWS_WITH_AS(read_image(write_bytes("bomb.png", bomb)),
                         doctest::Contains("bomb.png: its header claims 20000 x 20000 pixels, "
                                           "more than its"),
                         InputError);
    // 100000 x 100000 RGBA is 4e10 values, refused before anything is allocated for them.
    const std::string huge = png_file(
        {png_header(100000, 100000, 8, 6), {"IDAT", deflated(std::string(5, '\0'))}, {"IEND", ""}});
    CHECK_THROWS_WITH_AS(read_image(write_bytes("huge.png", huge)),
                         doctest::Contains("huge.png: its header claims 100000 x 100000 pixels"),
                         InputError);
}

TEST_CASE("PNG stores srgb_byte() of every value, and says it is sRGB") {
    const fs::path path = temp_folder() / "bytes.png";
    const Image img = gradient();
    write_image(path, img);
    const Image back = read_image(path);
    REQUIRE(back.channel_count() == 3);
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            for (int c = 0; c < 3; ++c)
                CHECK(back.at(x, y)[c] == float(srgb_byte(img.at(x, y)[c])) / 255.0f);
        }
    }
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK(bytes.find("sRGB") != std::string::npos);
    CHECK(bytes.find("Software") != std::string::npos);
}

TEST_CASE("HDR stores each pixel as RGBE, within its shared exponent's precision") {
    const fs::path path = temp_folder() / "rgbe.hdr";
    Image img = gradient();
    img.at(0, 0)[0] = -1.0f;  // cannot be stored: 0
    img.at(1, 0)[0] = img.at(1, 0)[1] = img.at(1, 0)[2] = 0.0f;
    img.at(2, 0)[0] = 1000.0f;
    write_image(path, img);
    const Image back = read_image(path);  // (through OpenImageIO: another library's reader)
    REQUIRE(back.width == img.width);
    REQUIRE(back.height == img.height);
    REQUIRE(back.channel_count() == 3);
    CHECK(back.at(0, 0)[0] == 0.0f);
    CHECK(back.at(1, 0)[1] == 0.0f);
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            const float* p = img.at(x, y);
            const float largest = std::max({p[0], p[1], p[2]});
            for (int c = 0; c < 3; ++c) {
                CAPTURE(x);
                CAPTURE(y);
                const float want = std::max(p[c], 0.0f);
                // An 8-bit mantissa under the largest component's exponent.
                CHECK(std::abs(back.at(x, y)[c] - want) <= largest / 128.0f);
            }
        }
    }
}

TEST_CASE("other formats write and leave no temporary files") {
    const fs::path dir = temp_folder() / "formats";
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const char* name : {"a.hdr", "a.pfm", "a.jpg", "a.tif"}) {
        write_image(dir / name, gradient());
        CHECK(fs::exists(dir / name));
    }
    const Image pfm = read_image(dir / "a.pfm");
    CHECK(pfm.at(3, 1)[0] == gradient().at(3, 1)[0]);
    CHECK(pfm.at(3, 1)[1] == gradient().at(3, 1)[1]);
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        ++files;
        CHECK(e.path().filename().string()[0] != '.');
    }
    CHECK(files == 4);
}

TEST_CASE("output paths are checked before rendering") {
    CHECK_THROWS_WITH_AS(check_output_path("out.bmp"),
                         doctest::Contains("unknown image extension '.bmp'"), InputError);
    CHECK_THROWS_WITH_AS(check_output_path("/nonexistent/folder/out.png"),
                         doctest::Contains("does not exist"), InputError);
    CHECK_NOTHROW(check_output_path(temp_folder() / "x.exr"));
    CHECK_THROWS_WITH_AS(read_image("/nonexistent.exr"), doctest::Contains("does not exist"),
                         InputError);
}

TEST_CASE("a crop keeps its place in the frame in EXR, and is the crop alone elsewhere") {
    const std::filesystem::path dir = std::filesystem::temp_directory_path();
    Image crop = make_image(3, 2, {"R", "G", "B"});
    for (size_t i = 0; i < crop.pixels.size(); ++i)
        crop.pixels[i] = 0.1f * static_cast<float>(i);
    crop.x = 10;
    crop.y = 20;
    crop.full_width = 64;
    crop.full_height = 48;
    const auto exr = dir / ("hcrt_test_crop_" + std::to_string(::getpid()) + ".exr");
    write_image(exr, crop);
    const Image back = read_image(exr);
    CHECK(back.width == 3);
    CHECK(back.height == 2);
    CHECK(back.x == 10);
    CHECK(back.y == 20);
    CHECK(back.full_width == 64);
    CHECK(back.full_height == 48);
    CHECK(back.pixels == crop.pixels);
    const auto pfm = dir / ("hcrt_test_crop_" + std::to_string(::getpid()) + ".pfm");
    write_image(pfm, crop);
    const Image flat = read_image(pfm);
    CHECK(flat.width == 3);
    CHECK(flat.height == 2);
    CHECK(flat.pixels == crop.pixels);
    std::filesystem::remove(exr);
    std::filesystem::remove(pfm);
}

namespace {

// A width x height image of `channels` placed at (x0, y0) of a full_width x full_height
// frame, each pixel's channels set by fill(x, y, p).
template <typename Fill>
Image placed(int width, int height, std::vector<std::string> channels, int x0, int y0,
             int full_width, int full_height, Fill fill) {
    Image img = make_image(width, height, std::move(channels));
    img.x = x0;
    img.y = y0;
    img.full_width = full_width;
    img.full_height = full_height;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x)
            fill(x, y, img.at(x, y));
    }
    return img;
}

// A 21 x 10 image placed at (16, 8) of a 48 x 32 frame: every channel different per pixel.
Image placed_image() {
    return placed(21, 10, {"R", "G", "B", "polygonID", "Z"}, 16, 8, 48, 32,
                  [](int x, int y, float* p) {
                      p[0] = x / 20.0f;
                      p[1] = y / 9.0f;
                      p[2] = 0.25f + 0.01f * float(x * y);
                      p[3] = static_cast<float>(x * 1000 + y + 1);
                      p[4] = 2.0f + x;
                  });
}

// The part of `img` in frame rows [y0, y1) and columns [x0, x1), placed in the frame.
Image part_of(const Image& img, int x0, int y0, int x1, int y1) {
    Image part = make_image(x1 - x0, y1 - y0, img.channels);
    part.x = x0;
    part.y = y0;
    for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
            std::copy_n(img.at(x - img.x, y - img.y), img.channel_count(), part.at(x - x0, y - y0));
        }
    }
    return part;
}

void check_same_channels(const Image& back, const Image& img) {
    REQUIRE(back.width == img.width);
    REQUIRE(back.height == img.height);
    CHECK(back.x == img.x);
    CHECK(back.y == img.y);
    for (int c = 0; c < img.channel_count(); ++c) {
        const int b = back.channel_index(img.channels[c]);
        REQUIRE(b >= 0);
        for (int y = 0; y < img.height; ++y) {
            for (int x = 0; x < img.width; ++x)
                REQUIRE(back.at(x, y)[b] == img.at(x, y)[c]);
        }
    }
}

}  // namespace

TEST_CASE("a streamed EXR, in tiles or in bands, holds the same pixels as one written whole") {
    const Image img = placed_image();
    CHECK(tiled_for(ImageFormat::exr, img, 8));
    CHECK_FALSE(tiled_for(ImageFormat::exr, img, 12));  // x = 16 is off a 12-pixel grid
    CHECK_FALSE(tiled_for(ImageFormat::png, img, 8));
    CHECK_FALSE(tiled_for(ImageFormat::tif, img, 8));  // TIFF tiles are multiples of 16
    const fs::path tiled = temp_folder() / "tiled.exr";
    {
        ImageFileStream stream(tiled, img, 8);
        for (int y = 8; y < 18; y += 8) {
            for (int x = 16; x < 37; x += 8)
                stream.write(part_of(img, x, y, std::min(x + 8, 37), std::min(y + 8, 18)));
        }
        stream.finish();
    }
    check_same_channels(read_image(tiled), img);
    const fs::path banded = temp_folder() / "banded.exr";
    {
        ImageFileStream stream(banded, img, 0);
        stream.write(part_of(img, 16, 8, 37, 11));
        stream.write(part_of(img, 16, 11, 37, 18));
        stream.finish();
    }
    check_same_channels(read_image(banded), img);
}

TEST_CASE("a streamed PFM puts bands in their rows, bottom row first in the file") {
    Image img = placed_image();
    const fs::path whole = temp_folder() / "whole.pfm", banded = temp_folder() / "banded.pfm";
    write_image(whole, img);
    {
        ImageFileStream stream(banded, img, 0);
        for (int y = 8; y < 18; y += 4)
            stream.write(part_of(img, 16, y, 37, std::min(y + 4, 18)));
        stream.finish();
    }
    CHECK(read_input_file(whole, "image", 1 << 20) == read_input_file(banded, "image", 1 << 20));
}

TEST_CASE("a stream that is not finished leaves no file, not even a temporary one") {
    const fs::path dir = temp_folder() / "abandoned";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const Image img = placed_image();
    for (const char* name : {"a.exr", "a.png", "a.pfm", "a.tif"}) {
        ImageFileStream stream(dir / name, img, 0);
        stream.write(part_of(img, 16, 8, 37, 12));
    }
    CHECK(fs::is_empty(dir));
}

namespace {

// A 37 x 21 image placed at (16, 32) of a 64 x 64 frame, on a 16-pixel tile grid, with values
// below 0, above 1, and every step of a ramp in between.
Image ramp_image() {
    return placed(37, 21, {"R", "G", "B"}, 16, 32, 64, 64, [](int x, int y, float* p) {
        p[0] = (x - 2) / 32.0f;
        p[1] = y / 20.0f;
        p[2] = 0.5f + 0.4f * std::sin(0.3f * float(x + 2 * y));
    });
}

// Writes `img` to `path` as tiles of `tile` pixels (0: bands of 4 rows), out of order.
void write_streamed(const fs::path& path, const Image& img, int tile) {
    ImageFileStream stream(path, img, tile);
    if (tile > 0) {
        for (int y = img.y + img.height - 1 - (img.y + img.height - 1) % tile; y >= img.y;
             y -= tile) {
            for (int x = img.x; x < img.x + img.width; x += tile) {
                stream.write(part_of(img, x, y, std::min(x + tile, img.x + img.width),
                                     std::min(y + tile, img.y + img.height)));
            }
        }
    } else {
        for (int y = img.y; y < img.y + img.height; y += 4)
            stream.write(
                part_of(img, img.x, y, img.x + img.width, std::min(y + 4, img.y + img.height)));
    }
    stream.finish();
}

}  // namespace

TEST_CASE("TIFF stores 16-bit sRGB codes, in tiles or strips, as another library reads them") {
    const Image img = ramp_image();
    REQUIRE(tiled_for(ImageFormat::tif, img, 16));
    for (int tile : {16, 0}) {
        CAPTURE(tile);
        const fs::path path = temp_folder() / ("ramp" + std::to_string(tile) + ".tif");
        write_streamed(path, img, tile);
        const Image back = read_image(path);  // (through OpenImageIO: another library's reader)
        REQUIRE(back.width == img.width);
        REQUIRE(back.height == img.height);
        REQUIRE(back.channel_count() == 3);
        for (int y = 0; y < img.height; ++y) {
            for (int x = 0; x < img.width; ++x) {
                for (int c = 0; c < 3; ++c) {
                    const float code = std::lround(65535.0f * srgb_encode(img.at(x, y)[c]));
                    REQUIRE(std::abs(back.at(x, y)[c] * 65535.0f - code) < 1e-2f);
                }
            }
        }
    }
    // Both hold the same pixels; so do the bytes of two tiled files of the same image.
    const fs::path again = temp_folder() / "ramp16-again.tif";
    write_streamed(again, img, 16);
    CHECK(read_input_file(again, "image", 1 << 20) ==
          read_input_file(temp_folder() / "ramp16.tif", "image", 1 << 20));
}

TEST_CASE("JPEG stores the sRGB image within the loss of quality 95, in full colour") {
    const Image img = ramp_image();
    const fs::path path = temp_folder() / "ramp.jpg";
    write_streamed(path, img, 0);
    const Image back = read_image(path);
    REQUIRE(back.width == img.width);
    REQUIRE(back.height == img.height);
    double sum = 0, largest = 0;
    for (int y = 0; y < img.height; ++y) {
        for (int x = 0; x < img.width; ++x) {
            for (int c = 0; c < 3; ++c) {
                const double e = std::abs(back.at(x, y)[c] * 255.0 - srgb_byte(img.at(x, y)[c]));
                sum += e;
                largest = std::max(largest, e);
            }
        }
    }
    const double mean = sum / (3.0 * img.width * img.height);
    CAPTURE(mean);
    CAPTURE(largest);
    // Codes of 0..255. Chroma subsampled 2 x 2 (4:2:0, libjpeg's default) would give a mean
    // of 5 and a largest error of 43 here.
    CHECK(mean < 2.0);
    CHECK(largest < 16.0);
    CHECK(mean > 0.0);  // lossy: not a PNG under another name
}

TEST_CASE("a file that cannot be written whole says why, in every format, and leaves nothing") {
    // A file size limit: writes past 16 KB fail with EFBIG instead of raising SIGXFSZ.
    const fs::path dir = temp_folder() / "too-large";
    fs::remove_all(dir);
    fs::create_directories(dir);
    Image noise = make_image(256, 256, {"R", "G", "B"});
    uint32_t state = 12345;
    for (float& v : noise.pixels) {
        state = state * 1664525u + 1013904223u;
        v = float(state >> 8) / float(1 << 24);
    }
    struct rlimit saved {};
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &saved) == 0);
    const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    struct rlimit small = saved;
    small.rlim_cur = 16 << 10;
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &small) == 0);
    std::vector<std::string> messages;
    for (const char* name : {"a.exr", "a.png", "a.pfm", "a.hdr", "a.tif", "a.jpg"}) {
        try {
            write_image(dir / name, noise);
            messages.push_back(std::string(name) + ": written");
        } catch (const std::runtime_error& e) {
            messages.push_back(e.what());
        }
    }
    ::setrlimit(RLIMIT_FSIZE, &saved);
    std::signal(SIGXFSZ, old_handler);
    for (const std::string& m : messages) {
        CAPTURE(m);
        CHECK(m.rfind("cannot write " + (dir / "a.").string(), 0) == 0);
        CHECK(m.find(std::strerror(EFBIG)) != std::string::npos);
    }
    CHECK(fs::is_empty(dir));
}
