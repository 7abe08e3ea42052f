#include "core/file_read.h"

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace hcrt {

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

}  // namespace hcrt
