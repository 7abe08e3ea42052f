#pragma once
// The boundary between render/distributed/distributed.cpp and the MPI code in
// render/distributed/mpi_plugin.cpp.
//
// Only libhcrt_mpi.so links MPI, and distributed.cpp loads it with dlopen when hcrt runs
// under mpirun: a plain `hcrt render` neither loads Open MPI's libraries nor pays for them at
// start-up. Both sides are built from this tree with the same compiler, so C++ types cross
// the boundary; kMpiPluginVersion guards against a stale library from another build.
//
// The protocol, on MPI_COMM_WORLD (rank 0 holds the box queue and writes the image):
// - a rank's render thread asks rank 0 for a box (kRequest, empty) and gets its index, or -1
//   when none is left (kBox, one int64);
// - it sends each finished box back (kResult: the index as int64, then the box's pixels
//   inside the crop as floats, rows top to bottom, channels interleaved);
// - once its render has ended a rank says so (kFinished), or, if it failed, why (kFailed,
//   text); rank 0 serves until every other rank has finished or one has failed.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hcrt::detail {

inline constexpr int kMpiPluginVersion = 2;

enum MpiTag : int { kRequest = 1, kBox, kResult, kFinished, kFailed };

// What rank 0's server does with what it receives.
struct ServeHooks {
    // The next box, or -1 with must_wait where it is not to be handed out yet.
    std::function<long(bool& must_wait)> take;
    // A box's pixels arrived: `count` floats.
    std::function<void(long box, const float* pixels, size_t count)> done;
    // The render here has stopped (cancelled or failed): stop serving.
    std::function<bool()> stopped;
};

struct MpiPlugin {
    int version = kMpiPluginVersion;
    // MPI_Init_thread, asking for MPI_THREAD_SERIALIZED. Returns false and sets `error`.
    bool (*init)(int& rank, int& size, std::string& error) = nullptr;
    void (*finalize)() = nullptr;
    void (*abort)(int code) = nullptr;  // does not return

    // Rank 0: serves the other ranks until each has finished (""), one has failed (why), or
    // hooks.stopped().
    std::string (*serve)(const ServeHooks& hooks) = nullptr;
    // Any other rank, from any thread: the next box (kRequest, then kBox), and a finished
    // box (kResult).
    long (*request)() = nullptr;
    void (*send_result)(long box, const float* pixels, size_t count) = nullptr;
    // Any other rank, once its render has ended or failed.
    void (*send_finished)() = nullptr;
    void (*send_failed)(const std::string& why) = nullptr;

    // Collectives, called by every rank: sums `values` into rank 0's (elementwise); gives
    // every rank the least and the greatest of the values passed; gives every rank every
    // rank's block of `values` (rank r's counts[r] values follow those of the ranks before
    // it; each rank passes its own block in place).
    void (*sum_to_root)(std::vector<double>& values) = nullptr;
    void (*min_max)(uint64_t value, uint64_t& min, uint64_t& max) = nullptr;
    void (*all_gather)(std::vector<double>& values, const std::vector<int>& counts) = nullptr;
};

}  // namespace hcrt::detail

// The library's one exported symbol.
extern "C" const hcrt::detail::MpiPlugin* hcrt_mpi_plugin();
