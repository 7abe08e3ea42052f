#pragma once
// A render's checkpoint (`hcrt render ... --checkpoint`): a file beside the output that keeps
// what the render has finished, so that running the same command again resumes it.
//
// The file is a header, then records appended as the render goes: the pre-passes' solution
// (radiosity and the irradiance cache's records, once, when they are done) and each finished
// item-buffer box's pixels. Every record carries a hash of its kind, index and bytes; the
// header holds the render's fingerprint (its scene, settings, crop and channels). A record is
// written by one write() to a file opened for appending, so a process killed while it writes
// leaves at most a torn last record, which a reader finds by its hash and drops; it never
// trusts a record whose hash does not match. A file of another render (another fingerprint or
// size) is refused.
//
// File layout (little-endian, as this machine writes it):
//   header: "HCRTCKP1", u64 fingerprint, u32 boxes, u32 channels
//   record: u32 kind, u32 index, u64 count of floats or doubles, the values, u64 hash

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace hcrt {

// What a render keeps: its boxes' pixels (the part of each inside the crop, row by row,
// channels interleaved) by box index, and the pre-passes' solution as numbers.
struct CheckpointContents {
    std::map<size_t, std::vector<float>> boxes;
    std::optional<std::vector<double>> prepass;
    bool dropped_tail = false;  // a torn or damaged last part was left out
    uint64_t valid_bytes = 0;   // the header and the whole records before any such part
};

// Reads `path`, made for the render with this fingerprint, box count and channel count.
// Returns nothing when the file does not exist; throws InputError naming the file when it is
// not a checkpoint or belongs to another render.
std::optional<CheckpointContents> read_checkpoint(const std::filesystem::path& path,
                                                  uint64_t fingerprint, size_t boxes,
                                                  size_t channels);

class CheckpointWriter {
  public:
    // Opens `path` to append to it: a new file with its header, or, given what
    // read_checkpoint() read of it, the file cut to its valid records. Throws InputError
    // naming the file when it cannot be written.
    CheckpointWriter(const std::filesystem::path& path, uint64_t fingerprint, size_t boxes,
                     size_t channels, const CheckpointContents* kept);
    ~CheckpointWriter();
    CheckpointWriter(const CheckpointWriter&) = delete;
    CheckpointWriter& operator=(const CheckpointWriter&) = delete;

    // Records are appended from any thread, one at a time.
    void add_box(size_t index, const float* pixels, size_t count);
    void add_prepass(const std::vector<double>& values);
    // Closes and removes the file (the render is done).
    void remove();

  private:
    void append(uint32_t kind, uint32_t index, const void* values, size_t bytes, size_t count);

    std::filesystem::path m_path;
    std::FILE* m_file = nullptr;
    std::mutex m_mutex;
};

// The checkpoint of output `output`: OUT.checkpoint beside it.
std::filesystem::path checkpoint_path(const std::filesystem::path& output);

}  // namespace hcrt
