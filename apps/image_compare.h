#pragma once
// Error statistics of an image against a reference: the core of `hcrt compare` and of the
// experiments.

#include <string>

#include "core/image/image.h"

namespace hcrt::app {

struct ImageErrors {
    double pixels = 0;  // pixels compared
    double rmse = 0;    // over R, G, B of those pixels
    double mean_abs = 0;
    double max_abs = 0;
    int max_x = 0, max_y = 0;
    double mean_rel = 0;  // |A - B| / max(|B|, 1% of B's mean)
    double max_rel = 0;
    double mean_reference = 0;
    // The largest error of a pixel over its brightness: max over R, G, B of |A - B| over the
    // largest of B's channels (raised to 1% of B's mean), so a dim channel of a coloured
    // surface does not count as a large error.
    double max_pixel_rel = 0;
    int max_pixel_x = 0, max_pixel_y = 0;
    // Pixels with a NaN or infinite R, G or B, left out of every figure above. A comparison
    // with any of them fails: an RMSE over the rest would hide them.
    double nonfinite_a = 0, nonfinite_b = 0;
};

// Compares the R, G, B channels of `a` against reference `b`; with mask >= 0 only the pixels
// whose objectID AOV in `a` is mask + 1; with `interior` only the pixels whose 3 x 3
// neighbourhood shows one polygon in `a`'s polygonID AOV and that are not a light (every
// channel of `b` at most 1), so edges, which renderers place and filter differently within a
// pixel, are left out. Throws InputError (naming the files) for images of
// different sizes, a missing objectID channel or an empty mask. `error_image`, if given,
// receives |A - B|.
ImageErrors compare_images(const Image& a, const Image& b, int mask, bool interior,
                           const std::string& a_name, const std::string& b_name,
                           Image* error_image = nullptr);

}  // namespace hcrt::app
