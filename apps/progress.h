#pragma once
// Progress reporting on stderr for long work: a bar redrawn in place when stderr is a terminal
// (percent, elapsed, remaining), a plain line every few seconds otherwise, nothing when quiet.

#include <chrono>
#include <string>

namespace hcrt::app {

class Progress {
  public:
    Progress(std::string label, bool quiet);
    // Called with the fraction done (0 to 1), possibly often.
    void update(double fraction);
    // Ends the bar's line.
    void finish();

  private:
    std::string m_label;
    bool m_quiet;
    bool m_terminal;
    std::chrono::steady_clock::time_point m_start;
    std::chrono::steady_clock::time_point m_last;
    bool m_drawn = false;
};

std::string format_duration(double seconds);

}  // namespace hcrt::app
