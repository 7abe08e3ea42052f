#pragma once
// Every integrator setting of a render: the scene file's `render` block, each key overridable
// from the command line (`--set render.KEY=VALUE`). docs/scene-format.md documents each.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace hcrt {

enum class FormFactorRule {
    exact,   // each pixel's delta form factor integrated exactly over its square (default)
    centre,  // the classic pixel-centre formula of Cohen & Greenberg 1985
};

enum class IntegratorKind {
    hemicube,   // the paper's method, eq. (4) and (5)
    exact,      // analytic direct light from polygonal emitters (the reference)
    automatic,  // per emitter and point, the cheaper of the two ("auto")
};
// Their names in the scene file and on the command line, in IntegratorKind's order.
inline constexpr std::array<std::string_view, 3> kIntegratorNames = {"hemicube", "exact", "auto"};

// The range of every hemi-cube resolution n (even).
inline constexpr int kMinHemicube = 8;
inline constexpr int kMaxHemicube = 512;

// Light that arrives after bouncing off other surfaces.
enum class IndirectKind {
    none,       // direct light only, as the paper (default)
    radiosity,  // a radiosity pre-pass, gathered through a hemi-cube at each shaded point
};

// What adaptive supersampling compares between a cell's corners.
enum class AdaptiveMeasure {
    display,  // the values a display shows: clipped to [0, 1] and sRGB-encoded (default)
    linear,   // the linear intensities themselves (the paper's absolute difference)
};

struct RenderSettings {
    IntegratorKind integrator = IntegratorKind::hemicube;
    int hemicube = 32;            // n: top face n x n, side faces n x n/2 (kMinHemicube ...)
    bool light_directed = true;   // hemi-cubes rasterized only in windows over the emitters
    int emitter_resolution = 16;  // K: light-directed windows give each emitter ~K x K pixels
    bool exact_outline = true;    // light-directed: emitters' outlines exact, not sampled
    FormFactorRule form_factors = FormFactorRule::exact;
    bool xy_jitter = false;            // primary rays jittered within their (sub)pixel
    bool orientation_jitter = false;   // each hemi-cube turned at random about its normal
    int adaptive_depth = 0;            // adaptive supersampling: maximum subdivisions, 0 = off
    double adaptive_threshold = 0.08;  // subdivide where corners differ by more, measured as:
    AdaptiveMeasure adaptive_measure = AdaptiveMeasure::display;
    int grid = 1;              // m x m jittered (when xy_jitter) grid per pixel
    int reflection_depth = 2;  // reflection frusta nested at most this deep
    double clip = 0.0;         // intensity clipping: clamp each sample to this, 0 = off
    uint64_t seed = 1;
    int box = 64;  // item-buffer box size in image pixels
    IndirectKind indirect = IndirectKind::none;
    double patch_size = 0.0;            // radiosity patches' edge, scene units; 0: diagonal / 20
    double radiosity_tolerance = 1e-3;  // pre-pass: stop when B changes by less (relative)
    int gather_hemicube = 12;           // n of the final gather's hemi-cube
    // Radiosity's final gather interpolated between sparse records (an irradiance cache):
    // their accuracy a, the spacing of the lattices they are placed on, in image pixels, and
    // the n of their hemi-cubes.
    bool irradiance_cache = true;
    double irradiance_accuracy = 0.15;
    int irradiance_min_spacing = 2;
    int irradiance_max_spacing = 32;
    int irradiance_hemicube = 48;
    double offset_share = 1e-6;  // hemi-cube offset along the normal, x scene diagonal ("offset")
};

}  // namespace hcrt
