#include "render/direct/delta_form_factors.h"

#include <map>
#include <memory>
#include <mutex>

#include "core/check.h"
#include "core/form_factor.h"
#include "raster/target.h"

namespace hcrt {
namespace {

// Pixel (i, j) of the top face, or of a side face in its own coordinates (a across, b up);
// the four sides are the same up to a turn about the normal.
double pixel_value(bool top, int n, int i, int j, FormFactorRule rule) {
    const double d = 2.0 / n;
    const double a0 = -1.0 + i * d, a1 = a0 + d;
    const double b0 = top ? -1.0 + j * d : j * d, b1 = b0 + d;
    if (rule == FormFactorRule::centre) {
        const double a = 0.5 * (a0 + a1), b = 0.5 * (b0 + b1);
        const double q = a * a + b * b + 1.0;
        return (top ? 1.0 : b) * d * d / (kPi * q * q);
    }
    // The pixel's square as a polygon above the receiver at the origin, normal +z.
    std::array<Vec3, 4> square;
    if (top) {
        square = {Vec3(a0, b0, 1), Vec3(a1, b0, 1), Vec3(a1, b1, 1), Vec3(a0, b1, 1)};
    } else {
        square = {Vec3(1, a0, b0), Vec3(1, a1, b0), Vec3(1, a1, b1), Vec3(1, a0, b1)};
    }
    return std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), square));
}

}  // namespace

double top_corner(double a, double b) {
    const double qa = 1.0 / std::sqrt(1.0 + a * a), qb = 1.0 / std::sqrt(1.0 + b * b);
    return (a * qa * std::atan(b * qa) + b * qb * std::atan(a * qb)) / (2.0 * kPi);
}

double side_corner(double a, double b) {
    const double q = 1.0 / std::sqrt(1.0 + b * b);
    return q * std::atan(a * q) / (2.0 * kPi);
}

double rectangle_form_factor(bool top, double a0, double a1, double b0, double b1) {
    if (top)
        return top_corner(a1, b1) - top_corner(a0, b1) - top_corner(a1, b0) + top_corner(a0, b0);
    return side_corner(a1, b0) - side_corner(a0, b0) - side_corner(a1, b1) + side_corner(a0, b1);
}

double DeltaFormFactors::face_sum(int f) const {
    double s = 0.0;
    for (double v : face[f])
        s += v;
    return s;
}

double DeltaFormFactors::total() const {
    double s = 0.0;
    for (int f = 0; f < kHemicubeFaces; ++f)
        s += face_sum(f);
    return s;
}

double DeltaFormFactors::at(int f, int i, int j) const {
    const int tiles_x = (n + kTileSize - 1) / kTileSize;
    return face[f][RasterTarget::index(tiles_x, i, j)];
}

DeltaFormFactors make_delta_form_factors(int n, FormFactorRule rule) {
    HCRT_CHECK(n >= 2 && n % 2 == 0);
    DeltaFormFactors t;
    t.n = n;
    t.rule = rule;
    const int tiles_x = (n + kTileSize - 1) / kTileSize;
    for (int f = 0; f < kHemicubeFaces; ++f) {
        const int h = f == 0 ? n : n / 2;
        const int tiles_y = (h + kTileSize - 1) / kTileSize;
        t.face[f].assign(static_cast<size_t>(tiles_x) * tiles_y * kTilePixels, 0.0);
    }
    // Top face, and one side computed once and copied to all four.
    for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i)
            t.face[0][RasterTarget::index(tiles_x, i, j)] = pixel_value(true, n, i, j, rule);
    }
    for (int j = 0; j < n / 2; ++j) {
        for (int i = 0; i < n; ++i) {
            const double v = pixel_value(false, n, i, j, rule);
            for (int f = 1; f < kHemicubeFaces; ++f)
                t.face[f][RasterTarget::index(tiles_x, i, j)] = v;
        }
    }
    return t;
}

const DeltaFormFactors& shared_delta_form_factors(int n, FormFactorRule rule) {
    static std::mutex mutex;
    static std::map<std::pair<int, FormFactorRule>, std::unique_ptr<DeltaFormFactors>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = cache[{n, rule}];
    if (!slot) slot = std::make_unique<DeltaFormFactors>(make_delta_form_factors(n, rule));
    return *slot;
}

}  // namespace hcrt
