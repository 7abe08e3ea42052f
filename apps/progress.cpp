#include "apps/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace hcrt::app {

std::string format_duration(double seconds) {
    char buf[64];
    if (!std::isfinite(seconds) || seconds < 0) return "?";
    if (seconds < 10) {
        std::snprintf(buf, sizeof buf, "%.2fs", seconds);
    } else if (seconds < 60) {
        std::snprintf(buf, sizeof buf, "%.1fs", seconds);
    } else if (seconds < 3600) {
        std::snprintf(buf, sizeof buf, "%dm%02ds", int(seconds) / 60, int(seconds) % 60);
    } else {
        std::snprintf(buf, sizeof buf, "%dh%02dm", int(seconds) / 3600, (int(seconds) / 60) % 60);
    }
    return buf;
}

Progress::Progress(std::string label, bool quiet)
    : m_label(std::move(label)),
      m_quiet(quiet),
      m_terminal(::isatty(STDERR_FILENO) != 0),
      m_start(std::chrono::steady_clock::now()),
      m_last(m_start) {}

void Progress::update(double fraction) {
    if (m_quiet) return;
    const auto now = std::chrono::steady_clock::now();
    const double since_last = std::chrono::duration<double>(now - m_last).count();
    const bool last = fraction >= 1.0;
    if (m_terminal ? (since_last < 0.1 && !last) : (since_last < 5.0)) return;
    m_last = now;
    const double elapsed = std::chrono::duration<double>(now - m_start).count();
    const double remaining = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : NAN;
    if (m_terminal) {
        const int width = 30;
        const int filled = static_cast<int>(std::lround(fraction * width));
        std::string bar(static_cast<size_t>(filled), '#');
        bar.resize(width, '.');
        std::fprintf(stderr, "\r%s [%s] %5.1f%%  elapsed %s  remaining %s   ", m_label.c_str(),
                     bar.c_str(), 100.0 * fraction, format_duration(elapsed).c_str(),
                     format_duration(remaining).c_str());
        m_drawn = true;
    } else {
        std::fprintf(stderr, "%s: %.1f%% done, elapsed %s, remaining %s\n", m_label.c_str(),
                     100.0 * fraction, format_duration(elapsed).c_str(),
                     format_duration(remaining).c_str());
    }
    std::fflush(stderr);
}

void Progress::finish() {
    if (m_drawn) std::fprintf(stderr, "\n");
    m_drawn = false;
}

}  // namespace hcrt::app
