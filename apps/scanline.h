#pragma once
// `--scanline Y=FILE`: the intensity along one image row, as CSV (x, R, G, B, luminance) or as
// an SVG plot of the luminance.

#include <optional>
#include <string>

#include "core/image/image.h"

namespace hcrt::app {

struct Scanline {
    int row = 0;
    std::string file;
    bool svg = false;
};

// Parses "Y=FILE"; throws InputError naming the option.
Scanline parse_scanline_option(const std::string& text);

// Rec. 709 luminance of linear RGB.
double luminance(const float* rgb);

void write_scanline(const Scanline& scanline, const Image& image, const std::string& title);

}  // namespace hcrt::app
