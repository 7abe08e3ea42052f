#include "core/file_read.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "core/error.h"

namespace hcrt {
namespace {

// The path of the temporary output being written, for output_being_written().
char g_writing[4096] = "";

}  // namespace

const char* output_being_written() {
    return g_writing;
}

WritingOutput::WritingOutput(const std::filesystem::path& tmp) {
    const std::string s = tmp.string();
    if (s.empty() || s.size() >= sizeof g_writing) return;
    g_writing[0] = '\0';
    std::memcpy(g_writing + 1, s.c_str() + 1, s.size());
    std::atomic_signal_fence(std::memory_order_seq_cst);
    g_writing[0] = s[0];  // the first byte last: a handler sees "" or the whole path
}

WritingOutput::~WritingOutput() {
    g_writing[0] = '\0';
    std::atomic_signal_fence(std::memory_order_seq_cst);
}

namespace {

bool starts_with(const std::string& bytes, std::string_view prefix) {
    return bytes.size() >= prefix.size() &&
           std::memcmp(bytes.data(), prefix.data(), prefix.size()) == 0;
}

}  // namespace

std::string lowercase_extension(const std::filesystem::path& path) {
    std::string s = path.extension().string();
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

std::string describe_content(const std::string& bytes) {
    if (starts_with(bytes, "ply\n") || starts_with(bytes, "ply\r\n")) return "a PLY mesh";
    if (starts_with(bytes, "glTF")) return "a binary glTF (.glb) mesh";
    if (starts_with(bytes, "\x89PNG")) return "a PNG image";
    if (starts_with(bytes, "\xff\xd8\xff")) return "a JPEG image";
    if (starts_with(bytes, "PK\x03\x04")) return "a ZIP archive";
    if (starts_with(bytes, "\x76\x2f\x31\x01")) return "an OpenEXR image";
    if (starts_with(bytes, "PF\n") || starts_with(bytes, "Pf\n")) return "a PFM image";
    if (starts_with(bytes, "II*") || starts_with(bytes, "MM\0*")) return "a TIFF image";
    const size_t first = bytes.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && bytes[first] == '{') return "JSON text";
    if (bytes.find('\0') < std::min<size_t>(bytes.size(), 4096)) return "binary data";
    return "";
}

double physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && size > 0 ? double(pages) * double(size) : 0.0;
}

std::string format_bytes(std::uintmax_t bytes) {
    char text[32];
    const double b = static_cast<double>(bytes);
    if (bytes < 1000) {
        std::snprintf(text, sizeof text, "%ju bytes", bytes);
    } else if (b < 1e6) {
        std::snprintf(text, sizeof text, "%.1f kB", b / 1e3);
    } else if (b < 1e9) {
        std::snprintf(text, sizeof text, "%.1f MB", b / 1e6);
    } else {
        std::snprintf(text, sizeof text, "%.1f GB", b / 1e9);
    }
    return text;
}

std::uintmax_t check_input_file(const std::filesystem::path& path, const std::string& what,
                                std::uintmax_t max_bytes) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec && ec.value() == ELOOP) {
        throw InputError(path.string(), "", "the " + what + " is a symbolic link loop");
    }
    if (ec && ec.value() == EACCES) {
        throw InputError(path.string(), "", "the " + what + " cannot be read (permission denied)");
    }
    if (st.type() == fs::file_type::not_found || (ec && ec.value() == ENOENT)) {
        throw InputError(path.string(), "", "the " + what + " does not exist");
    }
    if (ec) throw InputError(path.string(), "", "the " + what + " cannot be read: " + ec.message());
    if (st.type() == fs::file_type::directory) {
        throw InputError(path.string(), "", "the " + what + " is a folder, not a file");
    }
    if (st.type() != fs::file_type::regular) {
        const char* kind = st.type() == fs::file_type::character ? "a character device"
                           : st.type() == fs::file_type::block   ? "a block device"
                           : st.type() == fs::file_type::fifo    ? "a pipe"
                           : st.type() == fs::file_type::socket  ? "a socket"
                                                                 : "not a regular file";
        throw InputError(path.string(), "",
                         "the " + what + " is " + kind + "; only regular files are read");
    }
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw InputError(path.string(), "", "the " + what + " cannot be read: " + ec.message());
    if (size > max_bytes) {
        throw InputError(path.string(), "",
                         "the " + what + " is " + format_bytes(size) + ", over the limit of " +
                             format_bytes(max_bytes));
    }
    return size;
}

std::string read_input_file(const std::filesystem::path& path, const std::string& what,
                            std::uintmax_t max_bytes) {
    const std::uintmax_t size = check_input_file(path, what, max_bytes);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string(), "", "the " + what + " cannot be read");
    std::string bytes(static_cast<size_t>(size), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    // A file that shrank while it was read is cut short; one that grew is read to the size seen.
    bytes.resize(static_cast<size_t>(in.gcount()));
    if (in.bad()) throw InputError(path.string(), "", "the " + what + " cannot be read");
    return bytes;
}

std::filesystem::path temporary_output_path(const std::filesystem::path& path) {
    return path.parent_path() / ("." + path.stem().string() + ".tmp" + std::to_string(::getpid()) +
                                 path.extension().string());
}

void check_output_file(const std::filesystem::path& path, const std::string& what) {
    namespace fs = std::filesystem;
    fs::path folder = path.parent_path();
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) {
        throw InputError(path.string(), "", "the folder '" + folder.string() + "' does not exist");
    }
    const fs::file_status st = fs::status(path, ec);  // what a link points at
    if (st.type() == fs::file_type::directory) {
        throw InputError(path.string(), "", "the " + what + " is a folder, not a file name");
    }
    if (st.type() != fs::file_type::not_found && st.type() != fs::file_type::regular &&
        st.type() != fs::file_type::none) {
        throw InputError(path.string(), "",
                         "the " + what + " exists and is not a regular file; it is not replaced");
    }
    const fs::path tmp = temporary_output_path(path);
    const WritingOutput writing(tmp);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
        const int err = errno;
        throw InputError(
            path.string(), "",
            "cannot create a file in the folder '" + folder.string() + "': " + std::strerror(err));
    }
    ::close(fd);
    ::unlink(tmp.c_str());
}

PendingOutput::PendingOutput(const std::filesystem::path& path) : m_path(path) {
    std::filesystem::path folder = path.parent_path();
    if (folder.empty()) folder = ".";
#ifdef O_TMPFILE
    m_fd = ::open(folder.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
    if (m_fd >= 0) {
        // The libraries open the file by this name; without /proc they could not.
        m_write_path = "/proc/self/fd/" + std::to_string(m_fd);
        if (::access(m_write_path.c_str(), W_OK) != 0) {
            ::close(m_fd);
            m_fd = -1;
        }
    }
#endif
    if (m_fd >= 0) return;
    m_write_path = temporary_output_path(path);
    m_writing.emplace(m_write_path);
}

PendingOutput::~PendingOutput() {
    if (m_fd >= 0) ::close(m_fd);  // unnamed and not committed: the file goes with it
    if (!m_committed && !unnamed()) {
        std::error_code ec;
        std::filesystem::remove(m_write_path, ec);
    }
}

void PendingOutput::commit() {
    const std::string fail = "cannot move the finished file into place at " + m_path.string();
    std::error_code ec;
    if (unnamed()) {
        // A name for it, then that name moved over the output: linkat() cannot replace a file.
        // Only between the two does the file have a name of its own, which the signal
        // handlers remove.
        const std::filesystem::path named = temporary_output_path(m_path);
        std::filesystem::remove(named, ec);
        const WritingOutput writing(named);
        if (::linkat(AT_FDCWD, m_write_path.c_str(), AT_FDCWD, named.c_str(), AT_SYMLINK_FOLLOW) !=
            0)
            throw std::runtime_error(fail + ": " + std::strerror(errno));
        std::filesystem::rename(named, m_path, ec);
        if (ec) {
            std::filesystem::remove(named, ec);
            throw std::runtime_error(fail);
        }
    } else {
        std::filesystem::rename(m_write_path, m_path, ec);
        if (ec) throw std::runtime_error(fail);
        m_writing.reset();
    }
    m_committed = true;
}

}  // namespace hcrt
