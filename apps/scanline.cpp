#include "apps/scanline.h"

#include <cstdio>
#include <filesystem>

#include "apps/svg_plot.h"
#include "core/error.h"
#include "core/file_read.h"

namespace hcrt::app {

Scanline parse_scanline_option(const std::string& text) {
    const std::string where = "--scanline " + text;
    const size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
        throw InputError("", where, "expected Y=FILE");
    Scanline s;
    const std::string row = text.substr(0, eq);
    if (row.find_first_not_of("0123456789") != std::string::npos || row.size() > 6) {
        throw InputError("", where, "the row must be a non-negative integer");
    }
    s.row = std::stoi(row);
    s.file = text.substr(eq + 1);
    const std::string ext = std::filesystem::path(s.file).extension().string();
    if (ext == ".svg") {
        s.svg = true;
    } else if (ext != ".csv") {
        throw InputError("", where, "the file must end in .csv or .svg");
    }
    check_output_file(s.file, "--scanline file");
    return s;
}

double luminance(const float* rgb) {
    return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
}

void write_scanline(const Scanline& scanline, const Image& image, const std::string& title) {
    // The row and x are the frame's; a crop holds part of them.
    const int row = scanline.row - image.y;
    if (scanline.svg) {
        Plot plot;
        plot.title = title + ", row " + std::to_string(scanline.row);
        plot.x_label = "x (pixels)";
        plot.y_label = "luminance";
        PlotSeries s{"image", "#c03030", {}, {}, false};
        for (int x = 0; x < image.width; ++x) {
            s.x.push_back(image.x + x + 0.5);
            s.y.push_back(luminance(image.at(x, row)));
        }
        plot.series.push_back(s);
        write_text_file(scanline.file, render_svg(plot));
        return;
    }
    std::string text = "x,R,G,B,luminance\n";
    char line[160];
    for (int x = 0; x < image.width; ++x) {
        const float* p = image.at(x, row);
        std::snprintf(line, sizeof line, "%d,%.9g,%.9g,%.9g,%.9g\n", image.x + x, p[0], p[1], p[2],
                      luminance(p));
        text += line;
    }
    write_text_file(scanline.file, text);
}

}  // namespace hcrt::app
