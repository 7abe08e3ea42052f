// hcrt compare: error statistics of image A against reference B over R, G, B.

#include <array>
#include <cmath>
#include <cstdio>

#include "apps/commands.h"
#include "apps/image_compare.h"
#include "core/error.h"
#include "core/image/image.h"

namespace hcrt::app {
namespace {

// The indices of R, G, B in an image (by name, else its first three channels).
std::array<int, 3> rgb_channels(const Image& image, const std::string& file) {
    std::array<int, 3> idx{};
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        idx[c] = image.channel_index(names[c]);
        if (idx[c] < 0) idx[c] = c < image.channel_count() ? c : -1;
        if (idx[c] < 0) throw InputError(file, "", "the image has fewer than 3 channels");
    }
    return idx;
}

}  // namespace

ImageErrors compare_images(const Image& a, const Image& b, int mask_object, bool interior,
                           const std::string& a_name, const std::string& b_name,
                           Image* error_image) {
    if (a.width != b.width || a.height != b.height) {
        throw InputError(b_name, "",
                         "the images differ in size: " + std::to_string(a.width) + "x" +
                             std::to_string(a.height) + " against " + std::to_string(b.width) +
                             "x" + std::to_string(b.height));
    }
    const std::array<int, 3> ca = rgb_channels(a, a_name), cb = rgb_channels(b, b_name);
    const size_t pixels = static_cast<size_t>(a.width) * a.height;
    std::vector<char> in(pixels, 1);
    if (mask_object >= 0) {
        const int id = a.channel_index("objectID");
        if (id < 0)
            throw InputError(a_name, "",
                             "--mask needs the objectID AOV: render A with --aov to an .exr");
        for (size_t p = 0; p < pixels; ++p)
            in[p] = a.pixels[p * a.channels.size() + id] == float(mask_object + 1);
    }
    if (interior) {
        const int id = a.channel_index("polygonID");
        if (id < 0)
            throw InputError(a_name, "",
                             "--interior needs the polygonID AOV: render A with --aov to an .exr");
        const size_t stride = a.channels.size();
        std::vector<char> kept(pixels, 0);
        for (int y = 1; y + 1 < a.height; ++y) {
            for (int x = 1; x + 1 < a.width; ++x) {
                const size_t p = static_cast<size_t>(y) * a.width + x;
                const float polygon = a.pixels[p * stride + id];
                bool same = polygon > 0.0f;
                for (int dy = -1; dy <= 1 && same; ++dy) {
                    for (int dx = -1; dx <= 1 && same; ++dx)
                        same = a.pixels[(p + dy * a.width + dx) * stride + id] == polygon;
                }
                const float* ref = &b.pixels[p * b.channels.size()];
                const bool light = std::max({ref[cb[0]], ref[cb[1]], ref[cb[2]]}) > 1.0f;
                kept[p] = same && !light;
            }
        }
        for (size_t p = 0; p < pixels; ++p)
            in[p] = in[p] && kept[p];
    }
    ImageErrors e;
    auto finite = [](const Image& im, const std::array<int, 3>& ch, size_t p) {
        const float* v = &im.pixels[p * im.channels.size()];
        return std::isfinite(v[ch[0]]) && std::isfinite(v[ch[1]]) && std::isfinite(v[ch[2]]);
    };
    for (size_t p = 0; p < pixels; ++p) {
        if (!in[p]) continue;
        const bool fa = finite(a, ca, p), fb = finite(b, cb, p);
        e.nonfinite_a += !fa;
        e.nonfinite_b += !fb;
        in[p] = fa && fb;
    }
    for (size_t p = 0; p < pixels; ++p)
        e.pixels += in[p];
    if (e.pixels == 0 && e.nonfinite_a + e.nonfinite_b == 0) {
        if (mask_object < 0)
            throw InputError(a_name, "--interior", "no pixel of A is inside a polygon");
        throw InputError("", "--mask " + std::to_string(mask_object),
                         "no pixel of A shows object " + std::to_string(mask_object));
    }
    if (error_image) *error_image = make_image(a.width, a.height, {"R", "G", "B"});
    // Differences in float, as the images hold them; sums in double.
    auto value = [](const Image& im, size_t p, int c) {
        return im.pixels[p * im.channels.size() + c];
    };
    double sum_sq = 0, sum_abs = 0, sum_ref = 0;
    for (size_t p = 0; p < pixels; ++p) {
        if (!in[p]) continue;
        for (int c = 0; c < 3; ++c) {
            const float d = std::abs(value(a, p, ca[c]) - value(b, p, cb[c]));
            sum_sq += double(d) * d;
            sum_abs += d;
            sum_ref += std::abs(value(b, p, cb[c]));
            if (d > e.max_abs) {
                e.max_abs = d;
                e.max_x = static_cast<int>(p % a.width);
                e.max_y = static_cast<int>(p / a.width);
            }
            if (error_image) error_image->pixels[3 * p + c] = d;
        }
    }
    const double samples = std::max(1.0, 3.0 * e.pixels);
    e.rmse = std::sqrt(sum_sq / samples);
    e.mean_abs = sum_abs / samples;
    e.mean_reference = sum_ref / samples;
    // Relative error; denominators under 1% of the reference's mean are raised to it.
    const float floor_value = static_cast<float>(std::max(1e-12, 0.01 * e.mean_reference));
    double sum_rel = 0;
    for (size_t p = 0; p < pixels; ++p) {
        if (!in[p]) continue;
        float largest = floor_value, worst = 0.0f;
        for (int c = 0; c < 3; ++c) {
            largest = std::max(largest, std::abs(value(b, p, cb[c])));
            worst = std::max(worst, std::abs(value(a, p, ca[c]) - value(b, p, cb[c])));
        }
        if (worst / largest > e.max_pixel_rel) {
            e.max_pixel_rel = worst / largest;
            e.max_pixel_x = static_cast<int>(p % a.width);
            e.max_pixel_y = static_cast<int>(p / a.width);
        }
        for (int c = 0; c < 3; ++c) {
            const float d = std::abs(value(a, p, ca[c]) - value(b, p, cb[c]));
            const float rel = d / std::max(std::abs(value(b, p, cb[c])), floor_value);
            sum_rel += rel;
            e.max_rel = std::max(e.max_rel, double(rel));
        }
    }
    e.mean_rel = sum_rel / samples;
    return e;
}

int run_compare(const CompareArgs& args) {
    int mask = -1;
    if (!args.mask.empty()) {
        const std::string& t = args.mask;
        if (t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) {
            throw InputError("", "--mask " + t, "expected an object index (0 or more)");
        }
        mask = std::stoi(t);
    }
    if (!args.error_image.empty()) check_output_path(args.error_image);
    const Image a = read_image(args.a);
    const Image b = read_image(args.b);
    Image err;
    const ImageErrors e = compare_images(a, b, mask, args.interior, args.a, args.b,
                                         args.error_image.empty() ? nullptr : &err);
    if (args.csv) {
        std::printf(
            "rmse,mean_abs,max_abs,mean_rel,max_rel,pixels,nonfinite_a,nonfinite_b,mean_ref,"
            "max_pixel_rel\n"
            "%.9g,%.9g,%.9g,%.9g,%.9g,%.0f,%.0f,%.0f,%.9g,%.9g\n",
            e.rmse, e.mean_abs, e.max_abs, e.mean_rel, e.max_rel, e.pixels, e.nonfinite_a,
            e.nonfinite_b, e.mean_reference, e.max_pixel_rel);
    } else {
        std::printf("pixels compared   %.0f\n", e.pixels);
        std::printf("RMSE              %.6g\n", e.rmse);
        std::printf("mean |A-B|        %.6g\n", e.mean_abs);
        std::printf("max |A-B|         %.6g at (%d, %d)\n", e.max_abs, e.max_x, e.max_y);
        std::printf("mean relative     %.6g\n", e.mean_rel);
        std::printf("max relative      %.6g\n", e.max_rel);
        std::printf("mean |B|          %.6g\n", e.mean_reference);
        std::printf("RMSE / mean |B|   %.6g\n",
                    e.mean_reference > 0 ? e.rmse / e.mean_reference : 0.0);
        std::printf("max pixel rel.    %.6g at (%d, %d)\n", e.max_pixel_rel, e.max_pixel_x,
                    e.max_pixel_y);
        std::printf("non-finite        %.0f pixels in A, %.0f in B\n", e.nonfinite_a,
                    e.nonfinite_b);
    }
    if (!args.error_image.empty()) write_image(args.error_image, err);
    if (e.nonfinite_a + e.nonfinite_b > 0) {
        std::fflush(stdout);
        std::fprintf(stderr,
                     "hcrt: the comparison fails: %.0f pixels of %s and %.0f of %s are NaN or "
                     "infinite (left out of the figures above)\n",
                     e.nonfinite_a, args.a.c_str(), e.nonfinite_b, args.b.c_str());
        return 1;
    }
    return 0;
}

}  // namespace hcrt::app
