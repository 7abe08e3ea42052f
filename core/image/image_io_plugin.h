#pragma once
// The boundary between core/image/image.cpp and the image modules it loads on first use: the
// OpenEXR code in core/image/image_io_exr.cpp (libhcrt_exr.so), the libtiff and libjpeg-turbo code
// in core/image/image_io_tiff_jpeg.cpp (libhcrt_tiff_jpeg.so, writing only) and the OpenImageIO
// code in core/image/image_io_oiio.cpp (libhcrt_image_io.so: reading any other format, for
// `hcrt compare`).
//
// Debian's OpenImageIO pulls in about 260 shared libraries (OpenCV, ffmpeg, GDAL, ...), which
// take a noticeable share of a short render to load (docs/benchmarks.md, "Start-up"). So only
// libhcrt_image_io.so links OpenImageIO, and no render loads it. OpenEXR, libtiff and
// libjpeg-turbo load much faster, but programs that write none of their formats need not pay
// even that. Everything else, and every program that does
// no such I/O, starts without them.
//
// Both sides are built from this tree with the same compiler, so C++ types cross the boundary;
// kImageIoPluginVersion guards against a stale library from another build. Errors come back
// as text, never as exceptions, so the library needs none of core's code.

#include <cstdint>
#include <string>

#include "core/image/image.h"

namespace hcrt::detail {

inline constexpr int kImageIoPluginVersion = 4;

// Why an image whose header claims width x height pixels of `channels` channels is not read,
// when that is more than `max_values` values (see read_image()).
inline std::string too_many_values(long long width, long long height, long long channels,
                                   unsigned long long max_values) {
    return "its header claims " + std::to_string(width) + " x " + std::to_string(height) +
           " pixels of " + std::to_string(channels) + " channels, more than the " +
           std::to_string(max_values) + " values hcrt reads at once";
}

struct ImageIoPlugin {
    int version = kImageIoPluginVersion;
    // Opens `path` for an image of `layout`'s size, place and channels (its pixels unused) in
    // `format` (EXR in libhcrt_exr.so, JPEG or TIFF in libhcrt_tiff_jpeg.so), tiled with
    // `tile` x `tile` tiles where tile > 0 and the format has tiles. Returns the stream, or
    // null and sets `error`. Null in a module that only reads.
    void* (*open)(const std::string& path, const Image& layout, ImageFormat format, int tile,
                  std::string& error) = nullptr;
    // Writes a part of the image placed in the frame by its x and y: a tile, in order, for a
    // tiled stream; else the next band of whole rows. Display formats are encoded here.
    bool (*write_part)(void* stream, const Image& part, std::string& error) = nullptr;
    // Closes the file (`keep`) or abandons it, and frees the stream.
    bool (*close)(void* stream, bool keep, std::string& error) = nullptr;
    // Reads every channel as float (uint32 ID channels converted exactly), if the header
    // claims at most `max_values` values. Returns false and sets `error`. Null in a module
    // that only writes.
    bool (*read)(const std::string& path, uint64_t max_values, Image& image,
                 std::string& error) = nullptr;
};

}  // namespace hcrt::detail

// The library's one exported symbol.
extern "C" const hcrt::detail::ImageIoPlugin* hcrt_image_io_plugin();
