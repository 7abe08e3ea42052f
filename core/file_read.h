#pragma once
// Reading input files whole, with the checks every input gets before a byte is read: the path
// exists (a symbolic link loop is named as such), is a regular file (not a folder, a device
// such as /dev/zero, or a pipe), and is no larger than the caller's limit. Each failure is an
// InputError naming the file.

#include <cstdint>
#include <filesystem>
#include <optional>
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

// Checks before any long work that `path` can be written the way hcrt writes every output:
// a temporary file in the same folder, renamed into place. The folder must exist, a file must
// be creatable in it (the temporary file is created and removed again), and `path` must not be
// a folder or anything but a regular file (renaming onto /dev/null would replace the device).
// `what` names it in messages ("output image", "--scanline file"). Throws InputError.
void check_output_file(const std::filesystem::path& path, const std::string& what);

// The temporary name an output is written under: ".NAME.tmpPID.EXT" in the same folder.
std::filesystem::path temporary_output_path(const std::filesystem::path& path);

// The temporary output file being written at this moment, or "": for a signal handler, which
// must remove it before the process ends (reading it is async-signal-safe).
const char* output_being_written();

// Marks `tmp` as the temporary output being written for as long as it lives.
class WritingOutput {
  public:
    explicit WritingOutput(const std::filesystem::path& tmp);
    ~WritingOutput();
    WritingOutput(const WritingOutput&) = delete;
    WritingOutput& operator=(const WritingOutput&) = delete;
};

// An output file that a killed process does not leave behind. It is created without a name
// (O_TMPFILE) in the output's folder, written through write_path() (/proc/self/fd/N, which
// any library can open by name), and given its name only by commit(): a process killed at any
// moment before, even by SIGKILL, leaves nothing, as the kernel frees a file no name holds.
// Where the file system or /proc cannot do that, it is written under temporary_output_path()
// instead, which the signal handlers remove (WritingOutput). `path` must have passed
// check_output_file().
class PendingOutput {
  public:
    // Throws std::runtime_error when no file can be created in the folder.
    explicit PendingOutput(const std::filesystem::path& path);
    ~PendingOutput();  // the file is removed unless committed
    PendingOutput(const PendingOutput&) = delete;
    PendingOutput& operator=(const PendingOutput&) = delete;

    const std::filesystem::path& write_path() const { return m_write_path; }
    // Whether the file has no name until commit() (false: the temporary name is used).
    bool unnamed() const { return m_fd >= 0; }
    // Gives the finished file its name, replacing any file of that name. Throws
    // std::runtime_error when it cannot.
    void commit();

  private:
    std::filesystem::path m_path, m_write_path;
    int m_fd = -1;                           // the unnamed file
    std::optional<WritingOutput> m_writing;  // the named fallback
    bool m_committed = false;
};

// A path's extension in lower case (".exr", ".ply"): what picks a file's format.
std::string lowercase_extension(const std::filesystem::path& path);

// What a file's first bytes say it is, for messages ("a PNG image", "a PLY mesh", "JSON
// text", "binary data"); empty when they say nothing recognisable.
std::string describe_content(const std::string& bytes);

// The machine's physical memory in bytes (0 if unknown).
double physical_memory_bytes();

// "12.3 MB", "1.5 GB": a byte count for messages.
std::string format_bytes(std::uintmax_t bytes);

}  // namespace hcrt
