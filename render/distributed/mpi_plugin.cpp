// MPI for a render spread over processes: the whole of libhcrt_mpi.so, loaded by
// render/distributed/distributed.cpp only under mpirun (see render/distributed/mpi_plugin.h for the
// protocol).

#include "render/distributed/mpi_plugin.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

namespace hcrt {
namespace {

using detail::MpiTag;

// MPI_THREAD_SERIALIZED: one MPI call at a time in a process, from any thread.
std::mutex g_mpi;

// A rank asks for its next box as soon as it is handed one, so that the answer arrives while
// the box renders. One request is outstanding at a time, so each kBox answers it.
std::mutex g_request;
bool g_asked = false;    // a request is outstanding, to be answered in g_next
bool g_no_more = false;  // rank 0 has said that no box is left
int64_t g_next = -1;
MPI_Request g_reply;

// Waits sleep between polls, as MPI's blocking calls would spin a core that the render's
// threads need; rank 0's server backs off from the shortest to the longest while idle.
constexpr auto kPoll = std::chrono::microseconds(50);
constexpr auto kLongestPoll = std::chrono::microseconds(1000);

void wait_for(MPI_Request& request) {
    for (;;) {
        int flag = 0;
        {
            const std::lock_guard<std::mutex> lock(g_mpi);
            MPI_Test(&request, &flag, MPI_STATUS_IGNORE);
        }
        if (flag) return;
        std::this_thread::sleep_for(kPoll);
    }
}

void send_bytes(const void* data, size_t bytes, MpiTag tag) {
    const std::lock_guard<std::mutex> lock(g_mpi);
    MPI_Send(data, static_cast<int>(bytes), MPI_BYTE, 0, tag, MPI_COMM_WORLD);
}

bool init(int& rank, int& size, std::string& error) {
    // Ranks that all run on this machine ask Open MPI for its ob1 layer (shared memory there),
    // unless the user has chosen a messaging layer (OMPI_MCA_pml, which `mpirun --mca pml`
    // sets). Left to choose, Open MPI first starts its UCX layer, which fails without network
    // hardware, before it settles on ob1: a job on one machine starts sooner without that
    // (docs/benchmarks.md, "Two ranks against two threads"). Every rank decides alike, from
    // the sizes mpirun gives it.
    const char* world = std::getenv("OMPI_COMM_WORLD_SIZE");
    const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
    if (world && local && std::strcmp(world, local) == 0) ::setenv("OMPI_MCA_pml", "ob1", 0);
    int provided = 0;
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS) {
        error = "MPI_Init_thread failed";
        return false;
    }
    if (provided < MPI_THREAD_SERIALIZED) {
        error = "this MPI library does not allow MPI calls from more than one thread";
        return false;
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    return true;
}

void finalize() {
    MPI_Finalize();
}

[[noreturn]] void abort_job(int code) {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
}

std::string serve(const detail::ServeHooks& hooks) {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    std::deque<int> waiting;  // ranks that asked for a box, in the order they asked
    std::vector<char> message;
    int finished = 0;
    auto poll = kPoll;
    while (finished < size - 1) {
        if (hooks.stopped()) return "";
        bool busy = false;
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
        if (flag) {
            busy = true;
            int bytes = 0;
            MPI_Get_count(&status, MPI_BYTE, &bytes);
            message.resize(static_cast<size_t>(bytes) + 1);
            const int source = status.MPI_SOURCE;
            MPI_Recv(message.data(), bytes, MPI_BYTE, source, status.MPI_TAG, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE);
            switch (status.MPI_TAG) {
                case detail::kRequest:
                    waiting.push_back(source);
                    break;
                case detail::kResult: {
                    int64_t box = -1;
                    std::memcpy(&box, message.data(), sizeof box);
                    // Past the 8-byte index the floats are aligned as the buffer is.
                    const auto* pixels = reinterpret_cast<const float*>(message.data() + 8);
                    hooks.done(static_cast<long>(box), pixels,
                               (static_cast<size_t>(bytes) - 8) / 4);
                    break;
                }
                case detail::kFinished:
                    ++finished;
                    break;
                case detail::kFailed:
                    return "rank " + std::to_string(source) + ": " +
                           std::string(message.data(), static_cast<size_t>(bytes));
                default:
                    return "rank " + std::to_string(source) + " sent an unknown message";
            }
        }
        while (!waiting.empty()) {
            bool must_wait = false;
            const int64_t box = hooks.take(must_wait);
            if (box < 0 && must_wait) break;
            MPI_Send(&box, 1, MPI_INT64_T, waiting.front(), detail::kBox, MPI_COMM_WORLD);
            waiting.pop_front();
            busy = true;
        }
        if (busy) {
            poll = kPoll;
        } else {
            std::this_thread::sleep_for(poll);
            poll = std::min(poll * 2, kLongestPoll);
        }
    }
    return "";
}

void ask() {
    const std::lock_guard<std::mutex> lock(g_mpi);
    MPI_Send(nullptr, 0, MPI_BYTE, 0, detail::kRequest, MPI_COMM_WORLD);
    MPI_Irecv(&g_next, 1, MPI_INT64_T, 0, detail::kBox, MPI_COMM_WORLD, &g_reply);
    g_asked = true;
}

long request() {
    const std::lock_guard<std::mutex> one_at_a_time(g_request);
    if (g_no_more) return -1;
    if (!g_asked) ask();
    wait_for(g_reply);
    g_asked = false;
    const int64_t box = g_next;
    if (box < 0) {
        g_no_more = true;
        return -1;
    }
    ask();
    return static_cast<long>(box);
}

// Results on their way to rank 0, oldest first: each stays here until MPI is done with it.
// A box's result is too large for MPI to buffer, so a blocking send would wait, spinning a
// core, until rank 0's server received it; the rank renders its next box instead.
struct PendingResult {
    std::vector<char> message;
    MPI_Request request = MPI_REQUEST_NULL;
};
std::deque<PendingResult> g_results;  // under g_mpi
// More in flight than this, and the next send waits for the oldest.
constexpr size_t kMostPendingResults = 8;

// Drops the results that have arrived, oldest first, with g_mpi held.
void reap_results() {
    while (!g_results.empty()) {
        int flag = 0;
        MPI_Test(&g_results.front().request, &flag, MPI_STATUS_IGNORE);
        if (!flag) return;
        g_results.pop_front();
    }
}

// Waits until at most `most` results are in flight.
void wait_for_results(size_t most) {
    for (;;) {
        {
            const std::lock_guard<std::mutex> lock(g_mpi);
            reap_results();
            if (g_results.size() <= most) return;
        }
        std::this_thread::sleep_for(kPoll);
    }
}

void send_result(long box, const float* pixels, size_t count) {
    PendingResult result;
    result.message.resize(8 + count * sizeof(float));
    const int64_t index = box;
    std::memcpy(result.message.data(), &index, 8);
    std::memcpy(result.message.data() + 8, pixels, count * sizeof(float));
    wait_for_results(kMostPendingResults - 1);
    const std::lock_guard<std::mutex> lock(g_mpi);
    // (A deque keeps its elements in place as it grows, and a vector its bytes as it moves.)
    g_results.push_back(std::move(result));
    PendingResult& sent = g_results.back();
    MPI_Isend(sent.message.data(), static_cast<int>(sent.message.size()), MPI_BYTE, 0,
              detail::kResult, MPI_COMM_WORLD, &sent.request);
}

// After every result has arrived (MPI keeps the order of one rank's messages to another
// anyway; this also frees them before MPI_Finalize).
void send_finished() {
    wait_for_results(0);
    send_bytes(nullptr, 0, detail::kFinished);
}

void send_failed(const std::string& why) {
    send_bytes(why.data(), why.size(), detail::kFailed);
}

void sum_to_root(std::vector<double>& values) {
    std::vector<double> sum(values.size());
    MPI_Reduce(values.data(), sum.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, 0,
               MPI_COMM_WORLD);
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank == 0) values = sum;
}

void min_max(uint64_t value, uint64_t& lo, uint64_t& hi) {
    MPI_Allreduce(&value, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&value, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
}

void all_gather(std::vector<double>& values, const std::vector<int>& counts) {
    std::vector<int> displacements(counts.size(), 0);
    for (size_t r = 1; r < counts.size(); ++r)
        displacements[r] = displacements[r - 1] + counts[r - 1];
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, values.data(), counts.data(),
                   displacements.data(), MPI_DOUBLE, MPI_COMM_WORLD);
}

const detail::MpiPlugin kPlugin{detail::kMpiPluginVersion,
                                &init,
                                &finalize,
                                &abort_job,
                                &serve,
                                &request,
                                &send_result,
                                &send_finished,
                                &send_failed,
                                &sum_to_root,
                                &min_max,
                                &all_gather};

}  // namespace
}  // namespace hcrt

extern "C" __attribute__((visibility("default"))) const hcrt::detail::MpiPlugin* hcrt_mpi_plugin() {
    return &hcrt::kPlugin;
}
