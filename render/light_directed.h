#pragma once
// Light-directed hemi-cubes: the sum of eq. (4), Meyer 1990, taken only where the emitters are.
//
// A hemi-cube spends its pixels evenly over the hemisphere, but only the pixels that see an
// emitter add to eq. (4). A light-directed hemi-cube keeps the hemi-cube's eye, frame
// (orientation jitter included) and five faces, and rasterizes the scene only into windows:
// for each emitter polygon and each face its projection reaches, the rectangle of that face
// that holds the projection (clipped to the face), at a resolution of its own. Faces that no
// emitter reaches are not rasterized at all.
//
// Resolution. The window of emitter e on face f divides the whole face into nx columns and
// ny rows (the sides ny / 2 rows, raster/view.h make_hemicube_face()) and holds only the
// pixels over e's projection. nx and ny are at least the hemi-cube's n, and are raised until the
// projection covers about K x K pixels (K = render.emitter_resolution), with pixels shaped
// like the projection's bounding box (a thin light seen along a face's axis gets thin pixels).
// A window holds at most kMaxWindowPixels pixels and nx, ny are at most kMaxWindowResolution,
// so a large emitter costs no more than the face it fills did, and a tiny one no more than
// the cap.
//
// Sum. In its window only emitter e's pixels count, so windows that overlap count nothing
// twice: e's whole projection on f lies inside its window. Each pixel weighs the exact form
// factor of its rectangle (render/delta_form_factors.h rectangle_form_factor()), and a run of
// consecutive pixels along a row that see the same stored ID is one rectangle: four corner
// terms, however long the run. When K is small enough that nx = ny = n everywhere, every
// window lies on the hemi-cube's own pixel grid and samples the same pixel centres, so the sum
// is the full hemi-cube's (exact rule) up to rounding.

#include <array>
#include <vector>

#include "raster/visible_surface_processor.h"
#include "render/emitters.h"
#include "render/hemicube.h"

namespace hcrt {

inline constexpr int kMaxWindowResolution = 4096;  // nx, ny: the rasterizer's fast paths
inline constexpr int kMaxWindowPixels = 16384;
// Plane windows' grids turn at random by up to this much either way from the emitter's longest
// edge: occluders' edges then cross the grid at varied angles, and the quantization of where
// they cross averages out (an edge along a grid line is quantized to whole pixels). A long thin
// emitter turns by less, so that its box stays close to it (radians: an eighth of a turn in
// all).
inline constexpr double kMaxGridTurn = kPi / 8.0;
// Windows rasterized in one view: each adds its own scissor planes, and the rasterizer's
// batched path takes views of at most 16 distinct planes.
inline constexpr int kWindowsPerView = 3;

struct LightDirectedParams {
    HemicubeParams hemicube;  // n, offset and near, as for the full hemi-cube
    // render.emitter_resolution; 0 puts every window on the hemi-cube's own grid (nx = ny = n),
    // where the sum is the full hemi-cube's (for tests)
    int k = 16;
    int max_window_pixels = kMaxWindowPixels;
    // How a window's pixels weigh (render.emitter_outline): false sums the pixels that see the
    // emitter, as the full hemi-cube does; true takes the emitter's outline exactly (see
    // sum_window()).
    bool exact_outline = true;
};

// One window: what the rasterizer draws (its pixels [x0, x1) x [y0, y1)) and what its pixels
// mean. A face window (face >= 0) divides hemi-cube face `face` into nx x ny pixels; a plane
// window (face = -1) lays a grid of pixels step_s x step_t on the emitter's plane from `corner`
// (local coordinates, relative to the eye), the emitter's outline above the tangent plane in
// pixel units in state.outline[first_vertex ..], its exact form factor `form_factor`.
struct EmitterWindow {
    FaceView view;
    uint32_t emitter = 0;
    uint32_t stored = 0;  // the stored ID of the emitter's side the eye sees
    int face = -1;
    int nx = 0, ny = 0;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    Vec3 corner{0.0}, step_s{0.0}, step_t{0.0};
    double plane_distance = 0.0;
    int first_vertex = 0, vertex_count = 0;
    double form_factor = 0.0;
    int pixels() const { return (x1 - x0) * (y1 - y0); }
};

// Pixels [s, e) x [y0, ...) of a window that see occluders (scratch of sum_window()).
struct OccludedBlock {
    int s = 0, e = 0, y0 = 0;
};

// Per-thread memory.
struct LightDirectedState {
    std::array<RasterTarget, kWindowsPerView> targets;
    std::vector<EmitterWindow> windows;
    // Emitters the caller has summed itself (render.integrator = auto), by emitter index;
    // empty: none.
    std::vector<uint8_t> skip;
    std::vector<Vec3> polygon, clipped, clipped2;
    std::vector<Vec2> outline;        // per window, see EmitterWindow
    std::vector<Vec2> piece, piece2;  // scratch of sum_window()
    std::vector<Vec3> lifted;
    std::vector<uint8_t> occluded, inside, hidden;
    struct Crossing {
        int row;
        double x;
    };
    std::vector<Crossing> crossings;
    std::vector<int> band_lo, band_hi;
    std::vector<int32_t> depth_bits;
    std::vector<OccludedBlock> blocks, next_blocks;
    std::vector<double> line_a, line_qa, line_b, line_qb;
};

struct LightDirectedCounts {
    uint64_t windows = 0;
    uint64_t window_pixels = 0;
};

// The windows of the emitters seen from `eye` in `frame` (appended to `out`); `jitter` in
// [0, 1) offsets plane windows' grids.
void find_emitter_windows(const Scene& scene, const EmitterTable& emitters,
                          const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                          double jitter, LightDirectedState& state,
                          std::vector<EmitterWindow>& out);

// The sum over the windows' pixels q of I_q dF_q (eq. 4 without rho_d) at p with normal n, the
// hemi-cube turned by `angle` about n.
Rgb light_directed_gather(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const LightDirectedParams& params,
                          const Vec3& p, const Vec3& n, double angle, LightDirectedState& state,
                          RasterScratch& scratch, RasterStats& stats, LightDirectedCounts& counts);

// Eq. (4)'s sum over one rasterized window (its target as the rasterizer left it). With an
// exact outline, a pixel is occluded when it sees a surface nearer than the emitter's plane
// (through the pixel centre); the emitter's light is its exact form factor in this face less,
// for each run of occluded pixels along a row, the exact form factor of the part of the
// emitter's projection that the run's rectangle covers. A point that sees the whole emitter
// gets exactly its form factor, a point in umbra exactly nothing; only occluders' outlines are
// sampled. Without, the pixels that see the emitter count, with their rectangles' exact form
// factors.
Rgb sum_window(const EmitterWindow& w, const RasterTarget& target, const EmitterTable& emitters,
               LightDirectedState& state);

}  // namespace hcrt
