#pragma once
// A render spread over the processes of an MPI job (`mpirun -np K hcrt render ...`).
//
// Every rank loads the scene itself, from the same files (a shared file system, or the same
// copies on every machine); the ranks check that they did. Rank 0 holds the box queue and
// writes the image as it streams in; a server thread beside its render threads hands boxes
// to the other ranks as they ask, one box per request, so fast and slow ranks balance, and
// puts their finished boxes in place. Each box is rendered exactly as in one process, so the
// image is the same bytes. The other ranks' statistics are summed into rank 0's.
//
// MPI itself is in libhcrt_mpi.so (render/distributed/mpi_plugin.h), loaded only when hcrt runs
// under mpirun.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "render/integrator.h"

namespace hcrt {

class Distributed {
  public:
    // The MPI job hcrt runs in, or null when it was started without mpirun (or with one
    // process). Throws std::runtime_error when it runs under mpirun but cannot take part.
    static std::unique_ptr<Distributed> join_if_launched();
    ~Distributed();  // MPI_Finalize

    int rank() const { return m_rank; }
    int size() const { return m_size; }
    bool root() const { return m_rank == 0; }

    // Rank 0: RenderOptions::serve.
    std::function<std::string(BoxQueue&)> server();
    // Any other rank: RenderOptions::exchange.
    BoxExchange& exchange();
    // Any other rank, once its render has returned; or, when it threw, why.
    void finished();
    void failed(const std::string& why);

    // Collectives, called by every rank at the same point.
    //
    // Before any rank renders: `error` is what went wrong on this rank ("" for nothing).
    // Returns "" when no rank failed and every rank loaded the same scene (`fingerprint`);
    // else the one line to print, on the lowest rank that failed (rank 0 for a mismatch),
    // and "-" on the others, which print nothing. Either way, every rank then exits 2.
    std::string agree(const std::string& error, uint64_t fingerprint);
    int sum_to_root(int value);
    // Every rank's block of `values` to every rank (see RadiosityParams::share).
    void all_gather(std::vector<double>& values, const std::vector<int>& counts);
    // Rank 0's `values` to every rank (the others' are replaced).
    void broadcast(std::vector<double>& values);
    // Rank 0 gets every rank's statistics summed (wall time: the longest).
    RenderStats sum_to_root(const RenderStats& stats);

    // Ends every rank of the job with `code`.
    [[noreturn]] void abort(int code);

  private:
    Distributed() = default;
    class RemoteExchange;
    int m_rank = 0, m_size = 1;
    std::unique_ptr<RemoteExchange> m_exchange;
};

// What the ranks must agree on: the scene's geometry, camera and render settings.
uint64_t scene_fingerprint(const Scene& scene);

}  // namespace hcrt
