#pragma once
// Reading input files whole, with the checks every input gets before a byte is read: the path
// exists (a symbolic link loop is named as such), is a regular file (not a folder, a device
// such as /dev/zero, or a pipe), and is no larger than the caller's limit. Each failure is an
// InputError naming the file.

#include <cstdint>
#include <filesystem>
#include <string>

namespace hcrt {

// Scene files and MTL files are text a person writes: 64 MiB is far beyond any real one.
inline constexpr std::uintmax_t kMaxTextFileBytes = std::uintmax_t{64} << 20;
// Meshes: 4 GiB holds about 80 million triangles as binary STL, more than fits in memory here.
inline constexpr std::uintmax_t kMaxMeshFileBytes = std::uintmax_t{4} << 30;

// Checks `path` as above without reading it; returns its size in bytes. `what` names the file
// in messages ("scene file", "mesh file", "image").
std::uintmax_t check_input_file(const std::filesystem::path& path, const std::string& what,
                                std::uintmax_t max_bytes);

// check_input_file, then the whole file.
std::string read_input_file(const std::filesystem::path& path, const std::string& what,
                            std::uintmax_t max_bytes);

// "12.3 MB", "1.5 GB": a byte count for messages.
std::string format_bytes(std::uintmax_t bytes);

}  // namespace hcrt
