#pragma once
// A small SVG line plot: several series over a shared x axis, with axes, ticks and a legend.

#include <string>
#include <vector>

namespace hcrt::app {

struct PlotSeries {
    std::string label;
    std::string colour;  // any SVG colour
    std::vector<double> x, y;
    bool dashed = false;
};

struct Plot {
    std::string title;
    std::string x_label;
    std::string y_label;
    std::vector<PlotSeries> series;
};

// The plot as an SVG document.
std::string render_svg(const Plot& plot);

// Writes text to a file atomically (temporary name, then rename); throws on failure.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace hcrt::app
