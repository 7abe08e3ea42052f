#include "apps/interrupt.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

#include "core/file_read.h"

namespace hcrt::app {
namespace {

std::atomic<bool> g_interrupted{false};
std::atomic<bool> g_polling{false};
std::atomic<bool> g_silent{false};
std::atomic<const char*> g_message{"hcrt: interrupted; no image written\n"};

extern "C" void on_signal(int) {
    if (g_polling.load() && !g_interrupted.exchange(true)) return;
    // Only async-signal-safe calls from here on.
    const char* partial = output_being_written();
    if (partial[0] != '\0') ::unlink(partial);
    if (!g_silent.load()) {
        const char* message = g_message.load();
        [[maybe_unused]] const ssize_t ignored = ::write(2, message, std::strlen(message));
    }
    ::_exit(1);
}

}  // namespace

void install_interrupt_handlers() {
    struct sigaction action {};
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
}

void silence_interrupts() {
    g_silent = true;
}

void interrupts_end_a_job() {
    g_message =
        "hcrt: the job is ending (a rank failed or was stopped, or it was interrupted); "
        "no image written\n";
}

void end_silently_on_signals() {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
}

const std::atomic<bool>& interrupt_flag() {
    return g_interrupted;
}

PollInterrupts::PollInterrupts() {
    g_interrupted = false;
    g_polling = true;
}

PollInterrupts::~PollInterrupts() {
    g_polling = false;
}

}  // namespace hcrt::app
