#pragma once
// Ctrl-C (SIGINT) and SIGTERM, from the first line of main on.
//
// While a command polls for interrupts (a render, between and within item-buffer boxes), the
// first signal sets interrupt_flag() and the command stops within a pixel, prints that it was
// interrupted and exits with status 1. At any other time, and on a second signal, the process
// ends at once with status 1, removing the temporary file of an image being written: an
// interrupted run never leaves an output file, whole or partial.

#include <atomic>

namespace hcrt::app {

void install_interrupt_handlers();
// Signals end the process without a message from here on (still removing its output file):
// for the ranks of an MPI job but rank 0, which says it for the job.
void silence_interrupts();
// For rank 0 of an MPI job: a signal there (mpirun's SIGTERM when another rank has died, or
// Ctrl-C) says that the job is ending, not only that it was interrupted.
void interrupts_end_a_job();
// Signals end the process silently from here on: for a rank of an MPI job that is ending
// with nothing written, which mpirun may stop with SIGTERM on its way out.
void end_silently_on_signals();

// Set by the first signal while polling.
const std::atomic<bool>& interrupt_flag();

// Whether the running command polls interrupt_flag() (true from here until the guard ends).
class PollInterrupts {
  public:
    PollInterrupts();
    ~PollInterrupts();
    PollInterrupts(const PollInterrupts&) = delete;
    PollInterrupts& operator=(const PollInterrupts&) = delete;
};

}  // namespace hcrt::app
