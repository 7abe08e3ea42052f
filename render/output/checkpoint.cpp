#include "render/output/checkpoint.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include "core/error.h"

namespace hcrt {
namespace {

constexpr char kMagic[8] = {'H', 'C', 'R', 'T', 'C', 'K', 'P', '1'};
constexpr uint32_t kBoxRecord = 1, kPrepassRecord = 2;

// FNV-1a over the record's kind, index and bytes.
uint64_t record_hash(uint32_t kind, uint32_t index, const void* data, size_t bytes) {
    uint64_t h = 14695981039346656037ull;
    auto add = [&h](const unsigned char* p, size_t n) {
        for (size_t i = 0; i < n; ++i)
            h = (h ^ p[i]) * 1099511628211ull;
    };
    add(reinterpret_cast<const unsigned char*>(&kind), sizeof kind);
    add(reinterpret_cast<const unsigned char*>(&index), sizeof index);
    add(static_cast<const unsigned char*>(data), bytes);
    return h;
}

struct Header {
    char magic[8];
    uint64_t fingerprint;
    uint32_t boxes;
    uint32_t channels;
};

}  // namespace

std::filesystem::path checkpoint_path(const std::filesystem::path& output) {
    std::filesystem::path p = output;
    p += ".checkpoint";
    return p;
}

std::optional<CheckpointContents> read_checkpoint(const std::filesystem::path& path,
                                                  uint64_t fingerprint, size_t boxes,
                                                  size_t channels) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return std::nullopt;
    const std::string name = path.string();
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(name, "", "the checkpoint is not a regular file");
    std::FILE* f = std::fopen(name.c_str(), "rb");
    if (!f)
        throw InputError(name, "",
                         std::string("cannot read the checkpoint: ") + std::strerror(errno));
    struct Closer {
        std::FILE* f;
        ~Closer() { std::fclose(f); }
    } closer{f};
    Header h{};
    if (std::fread(&h, sizeof h, 1, f) != 1 || std::memcmp(h.magic, kMagic, sizeof kMagic) != 0)
        throw InputError(name, "the header", "not a checkpoint of hcrt");
    if (h.fingerprint != fingerprint || h.boxes != boxes || h.channels != channels) {
        throw InputError(name, "the header",
                         "the checkpoint was made for another scene or other settings (remove "
                         "it to start again)");
    }
    const uint64_t file_bytes = std::filesystem::file_size(path, ec);
    CheckpointContents c;
    c.valid_bytes = sizeof h;
    for (;;) {
        uint32_t kind = 0, index = 0;
        uint64_t count = 0;
        const size_t got = std::fread(&kind, 1, sizeof kind, f);
        if (got == 0) break;  // the end
        if (got < sizeof kind) {
            c.dropped_tail = true;
            break;
        }
        const bool head = std::fread(&index, sizeof index, 1, f) == 1 &&
                          std::fread(&count, sizeof count, 1, f) == 1;
        const bool known = (kind == kBoxRecord && index < boxes) || kind == kPrepassRecord;
        const size_t size = kind == kBoxRecord ? sizeof(float) : sizeof(double);
        // A count past what the file still holds is a torn or damaged record.
        const uint64_t left = file_bytes - std::min(file_bytes, c.valid_bytes + 16);
        if (!head || !known || count > left / size) {
            c.dropped_tail = true;
            break;
        }
        std::vector<unsigned char> bytes(static_cast<size_t>(count) * size);
        uint64_t hash = 0;
        if (std::fread(bytes.data(), 1, bytes.size(), f) != bytes.size() ||
            std::fread(&hash, sizeof hash, 1, f) != 1 ||
            hash != record_hash(kind, index, bytes.data(), bytes.size())) {
            c.dropped_tail = true;
            break;
        }
        c.valid_bytes += sizeof kind + sizeof index + sizeof count + bytes.size() + sizeof hash;
        if (kind == kBoxRecord) {
            std::vector<float>& box = c.boxes[index];
            box.resize(static_cast<size_t>(count));
            std::memcpy(box.data(), bytes.data(), bytes.size());
        } else {
            std::vector<double> values(static_cast<size_t>(count));
            std::memcpy(values.data(), bytes.data(), bytes.size());
            c.prepass = std::move(values);
        }
    }
    return c;
}

CheckpointWriter::CheckpointWriter(const std::filesystem::path& path, uint64_t fingerprint,
                                   size_t boxes, size_t channels, const CheckpointContents* kept)
    : m_path(path) {
    const std::string name = path.string();
    auto fail = [&name](const char* what) {
        throw InputError(name, "", std::string("cannot write the checkpoint: ") + what);
    };
    if (kept) {
        // A torn tail is cut off, so that what is appended follows the last whole record.
        std::error_code ec;
        std::filesystem::resize_file(path, kept->valid_bytes, ec);
        if (ec) fail(ec.message().c_str());
    }
    m_file = std::fopen(name.c_str(), kept ? "ab" : "wb");
    if (!m_file) fail(std::strerror(errno));
    if (!kept) {
        Header h{};
        std::memcpy(h.magic, kMagic, sizeof kMagic);
        h.fingerprint = fingerprint;
        h.boxes = static_cast<uint32_t>(boxes);
        h.channels = static_cast<uint32_t>(channels);
        if (std::fwrite(&h, sizeof h, 1, m_file) != 1 || std::fflush(m_file) != 0)
            fail(std::strerror(errno));
    }
}

CheckpointWriter::~CheckpointWriter() {
    if (m_file) std::fclose(m_file);
}

void CheckpointWriter::append(uint32_t kind, uint32_t index, const void* values, size_t bytes,
                              size_t count) {
    // The record in one buffer, written at once and flushed: a process killed now leaves it
    // whole or torn, never half-trusted.
    std::vector<unsigned char> record(sizeof kind + sizeof index + sizeof(uint64_t) + bytes +
                                      sizeof(uint64_t));
    unsigned char* p = record.data();
    const uint64_t n = count, hash = record_hash(kind, index, values, bytes);
    std::memcpy(p, &kind, sizeof kind);
    std::memcpy(p + 4, &index, sizeof index);
    std::memcpy(p + 8, &n, sizeof n);
    std::memcpy(p + 16, values, bytes);
    std::memcpy(p + 16 + bytes, &hash, sizeof hash);
    const std::lock_guard<std::mutex> lock(m_mutex);
    if (!m_file) return;
    if (std::fwrite(record.data(), 1, record.size(), m_file) != record.size() ||
        std::fflush(m_file) != 0)
        throw std::runtime_error(m_path.string() + ": cannot write the checkpoint");
}

void CheckpointWriter::add_box(size_t index, const float* pixels, size_t count) {
    append(kBoxRecord, static_cast<uint32_t>(index), pixels, count * sizeof(float), count);
}

void CheckpointWriter::add_prepass(const std::vector<double>& values) {
    append(kPrepassRecord, 0, values.data(), values.size() * sizeof(double), values.size());
}

void CheckpointWriter::remove() {
    const std::lock_guard<std::mutex> lock(m_mutex);
    if (m_file) std::fclose(m_file);
    m_file = nullptr;
    std::error_code ec;
    std::filesystem::remove(m_path, ec);
}

}  // namespace hcrt
