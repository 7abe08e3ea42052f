// hcrt compare: error statistics of image A against reference B, with OpenImageIO's image
// comparison and pixel statistics.

#include <cstdio>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "apps/commands.h"
#include "apps/image_compare.h"
#include "core/error.h"
#include "core/image.h"

namespace hcrt::app {
namespace {

// The R, G, B channels of an image as an ImageBuf (by name, else the first three).
OIIO::ImageBuf rgb_buffer(const Image& image, const std::string& file) {
    int idx[3];
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        idx[c] = image.channel_index(names[c]);
        if (idx[c] < 0) idx[c] = c < image.channel_count() ? c : -1;
        if (idx[c] < 0) throw InputError(file, "", "the image has fewer than 3 channels");
    }
    OIIO::ImageBuf buf(OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT));
    std::vector<float> rgb(static_cast<size_t>(image.width) * image.height * 3);
    for (size_t p = 0; p < rgb.size() / 3; ++p) {
        for (int c = 0; c < 3; ++c)
            rgb[3 * p + c] = image.pixels[p * image.channels.size() + idx[c]];
    }
    buf.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, rgb.data());
    return buf;
}

}  // namespace

ImageErrors compare_images(const Image& a, const Image& b, int mask_object,
                           const std::string& a_name, const std::string& b_name,
                           Image* error_image) {
    if (a.width != b.width || a.height != b.height) {
        throw InputError(b_name, "",
                         "the images differ in size: " + std::to_string(a.width) + "x" +
                             std::to_string(a.height) + " against " + std::to_string(b.width) +
                             "x" + std::to_string(b.height));
    }
    OIIO::ImageBuf A = rgb_buffer(a, a_name), B = rgb_buffer(b, b_name);
    const double total = double(a.width) * a.height;
    double counted = total;
    if (mask_object >= 0) {
        const int id = a.channel_index("objectID");
        if (id < 0)
            throw InputError(a_name, "",
                             "--mask needs the objectID AOV: render A with --aov to an .exr");
        OIIO::ImageBuf mask(OIIO::ImageSpec(a.width, a.height, 3, OIIO::TypeDesc::FLOAT));
        std::vector<float> m(static_cast<size_t>(a.width) * a.height * 3);
        counted = 0;
        for (size_t p = 0; p < m.size() / 3; ++p) {
            const bool in = a.pixels[p * a.channels.size() + id] == float(mask_object + 1);
            counted += in;
            m[3 * p] = m[3 * p + 1] = m[3 * p + 2] = in ? 1.0f : 0.0f;
        }
        if (counted == 0) {
            throw InputError("", "--mask " + std::to_string(mask_object),
                             "no pixel of A shows object " + std::to_string(mask_object));
        }
        mask.set_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, m.data());
        A = OIIO::ImageBufAlgo::mul(A, mask);
        B = OIIO::ImageBufAlgo::mul(B, mask);
    }
    // Pixels outside the mask are 0 in both: rescale means to the pixels counted.
    const double scale = total / counted;
    const OIIO::ImageBufAlgo::CompareResults cr = OIIO::ImageBufAlgo::compare(A, B, 0.0f, 0.0f);
    const OIIO::ImageBuf diff = OIIO::ImageBufAlgo::absdiff(A, B);
    const OIIO::ImageBufAlgo::PixelStats ref =
        OIIO::ImageBufAlgo::computePixelStats(OIIO::ImageBufAlgo::abs(B));
    ImageErrors e;
    e.pixels = counted;
    for (float v : ref.avg)
        e.mean_reference += v * scale / 3.0;
    // Relative error; denominators under 1% of the reference's mean are raised to it.
    const float floor_value = static_cast<float>(std::max(1e-12, 0.01 * e.mean_reference));
    const OIIO::ImageBuf denom = OIIO::ImageBufAlgo::max(OIIO::ImageBufAlgo::abs(B), floor_value);
    const OIIO::ImageBufAlgo::PixelStats rel =
        OIIO::ImageBufAlgo::computePixelStats(OIIO::ImageBufAlgo::div(diff, denom));
    for (int c = 0; c < 3; ++c) {
        e.mean_rel += rel.avg[c] * scale / 3.0;
        e.max_rel = std::max(e.max_rel, double(rel.max[c]));
    }
    e.rmse = cr.rms_error * std::sqrt(scale);
    e.mean_abs = cr.meanerror * scale;
    e.max_abs = cr.maxerror;
    e.max_x = cr.maxx;
    e.max_y = cr.maxy;
    if (error_image) {
        *error_image = make_image(a.width, a.height, {"R", "G", "B"});
        diff.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, error_image->pixels.data());
    }
    return e;
}

int run_compare(const CompareArgs& args) {
    if (!args.error_image.empty()) check_output_path(args.error_image);
    const Image a = read_image(args.a);
    const Image b = read_image(args.b);
    Image err;
    const ImageErrors e =
        compare_images(a, b, args.mask, args.a, args.b, args.error_image.empty() ? nullptr : &err);
    if (args.csv) {
        std::printf(
            "rmse,mean_abs,max_abs,mean_rel,max_rel,pixels\n%.9g,%.9g,%.9g,%.9g,%.9g,%.0f\n",
            e.rmse, e.mean_abs, e.max_abs, e.mean_rel, e.max_rel, e.pixels);
    } else {
        std::printf("pixels compared   %.0f\n", e.pixels);
        std::printf("RMSE              %.6g\n", e.rmse);
        std::printf("mean |A-B|        %.6g\n", e.mean_abs);
        std::printf("max |A-B|         %.6g at (%d, %d)\n", e.max_abs, e.max_x, e.max_y);
        std::printf("mean relative     %.6g\n", e.mean_rel);
        std::printf("max relative      %.6g\n", e.max_rel);
        std::printf("mean |B|          %.6g\n", e.mean_reference);
    }
    if (!args.error_image.empty()) write_image(args.error_image, err);
    return 0;
}

}  // namespace hcrt::app
