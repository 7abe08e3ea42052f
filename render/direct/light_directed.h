#pragma once
// Light-directed hemi-cubes: the sum of eq. (4), Meyer 1990, taken only where the emitters are.
//
// A hemi-cube spends its pixels evenly over the hemisphere, but only the pixels that see an
// emitter add to eq. (4). A light-directed hemi-cube keeps the hemi-cube's eye (p + offset n)
// and its turn (orientation jitter), and rasterizes the scene only into windows, one per
// emitter polygon (and face), each at a resolution of its own. docs/rendering.md has the
// whole story; in short, two kinds:
//
// Plane windows (exact outline, the default). A grid of square pixels on the emitter's own
// plane, over its part above p's tangent plane: K x K pixels over its area (K =
// render.emitter_resolution), at most kMaxWindowPixels over its box, along its longest edge
// turned at random by up to kMaxGridTurn and offset by a random fraction of a pixel. Only what
// lies between p's tangent plane and the emitter's plane is drawn (and, given a shaft cache,
// only the triangles of the window's shaft: render/direct/shaft_cache.h). The emitter's light is
// its exact form factor less that of its part under the hidden pixels (those whose centre sees a
// surface nearer than its plane), so an unoccluded emitter is exact, umbra exactly dark, and
// only occluders' outlines are sampled.
//
// Face windows (sampled outline). For each face of the hemi-cube the emitter's projection
// reaches, the rectangle of the face that holds it, with the face divided into nx x ny pixels
// (the sides ny / 2 rows, raster/view.h make_hemicube_face()): nx, ny at least the hemi-cube's
// n, raised until the projection covers about K x K pixels, at most kMaxWindowResolution. In its
// window only the emitter's own pixels count (its whole projection on the face lies inside, so
// overlapping windows count nothing twice), each with the exact form factor of its rectangle
// (render/direct/delta_form_factors.h rectangle_form_factor()); a run of pixels along a row that
// see the same stored ID is one rectangle. With K = 0 every window lies on the hemi-cube's own n x
// n grid and samples the same pixel centres, so the sum is the full hemi-cube's (exact rule) up to
// rounding.

#include <array>
#include <vector>

#include "raster/visible_surface_processor.h"
#include "render/direct/emitters.h"
#include "render/direct/hemicube.h"

namespace hcrt {

inline constexpr int kMaxWindowResolution = 4096;  // nx, ny: the rasterizer's fast paths
inline constexpr int kMaxWindowPixels = 16384;
// Plane windows' grids turn at random by up to this much either way from the emitter's longest
// edge: occluders' edges then cross the grid at varied angles, and the quantization of where
// they cross averages out (an edge along a grid line is quantized to whole pixels). A long thin
// emitter turns by less, so that its box stays close to it (radians: an eighth of a turn in
// all).
inline constexpr double kMaxGridTurn = kPi / 8.0;
inline constexpr double kTanHalfMaxGridTurn = 0.19891236737965800691;  // tan(pi / 16)
// Windows rasterized in one view: each adds its own scissor planes, and the rasterizer's
// batched path takes views of at most 16 distinct planes.
inline constexpr int kWindowsPerView = 3;
// A surface hides an emitter where it lies nearer than the emitter's plane by more than this
// share of the plane's distance (below any modelled gap), and by more than kPlaneSlack times
// the scene's diagonal (the rasterizer's W is float, and its rounding grows with the scene,
// not with the distance: seen from close to its plane, a ceiling the emitter is set into would
// hide it); nothing within that of the plane is drawn.
inline constexpr double kPlaneMargin = 1e-5;
inline constexpr double kPlaneSlack = 2e-6;

class ShaftCache;
struct ShaftLookup;

struct LightDirectedParams {
    HemicubeParams hemicube;  // n, offset and near, as for the full hemi-cube
    // render.emitter_resolution; 0 puts every window on the hemi-cube's own grid (nx = ny = n),
    // where the sum is the full hemi-cube's (for tests)
    int k = RenderSettings{}.emitter_resolution;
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
    // A surface hides the emitter where it lies nearer than this along W (at least 0; see
    // kPlaneMargin).
    double hide_distance = 0.0;
    int first_vertex = 0, vertex_count = 0;
    bool cut = false;  // the tangent plane cuts the emitter (a plane window)
    double form_factor = 0.0;
    int pixels() const { return (x1 - x0) * (y1 - y0); }
};

// Pixels [s, e) x [y0, ...) of a window that see occluders (scratch of sum_window()).
struct OccludedBlock {
    int s = 0, e = 0, y0 = 0;
};

// A plane window's pixels as bits, one per pixel, rows of `words` 64-bit words (bits past a
// row's width stay clear), made by sum_plane_window()'s first stages: whether a pixel sees an
// occluder, whether its centre lies inside the outline (even-odd, from the outline's crossings
// of the row's centre line), whether it lies within the outline's extent across the row's
// band [y, y + 1] (band_lo, band_hi per row; pixels beyond it do not touch the outline), and
// whether it is hidden.
struct WindowMasks {
    int width = 0, height = 0, words = 0;
    std::vector<uint64_t> occluded, inside, band, hidden;
    std::vector<int> band_lo, band_hi;
    struct Crossing {
        int row;
        double x;
    };
    std::vector<Crossing> crossings, sorted;  // of the rows' centre lines
    std::vector<int> row_first;
};

// The last stage of a plane window's sum: its counted pixels as blocks, and the outline
// clipped to each.
struct WindowBlocks {
    std::vector<OccludedBlock> open, next;
    std::vector<Vec2> piece, piece2;
    std::vector<Vec3> lifted;
};

// A face window's grid lines: their coordinates and 1 / sqrt(1 + coordinate^2), across (a)
// and up (b).
struct WindowLines {
    std::vector<double> a, qa, b, qb;
};

// Per-thread memory.
struct LightDirectedState {
    std::array<RasterTarget, kWindowsPerView> targets;
    std::vector<EmitterWindow> windows;
    // Emitters the caller has summed itself (render.integrator = auto), by emitter index;
    // empty: none.
    std::vector<uint8_t> skip;
    // Finding windows: an emitter in the local frame, and its clipped copies.
    std::vector<Vec3> polygon, clipped, clipped2;
    std::vector<Vec2> outline;  // per window, see EmitterWindow
    // Summing windows (sum_window()).
    WindowMasks masks;
    WindowBlocks blocks;
    WindowLines lines;
};

struct LightDirectedCounts {
    uint64_t windows = 0;
    uint64_t window_pixels = 0;  // rasterized
    uint64_t windows_clear = 0;  // not rasterized: their shafts hold nothing that can hide
    // not rasterized: their shafts' triangles miss the outline, or one hides all of it
    uint64_t windows_outline_clear = 0, windows_umbra = 0;
};

// Whether `eye` receives light from emitter e: off its plane, on a side that emits (`stored`,
// its stored ID; `distance`, the signed distance to its plane).
bool emitter_side_seen(const Scene& scene, const EmitterTable& emitters, uint32_t e,
                       const Vec3& eye, uint32_t& stored, double& distance);

// The windows of the emitters seen from `eye` in `frame` (appended to `out`); `jitter` in
// [0, 1) offsets plane windows' grids.
void find_emitter_windows(const Scene& scene, const EmitterTable& emitters,
                          const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                          double jitter, LightDirectedState& state,
                          std::vector<EmitterWindow>& out);

// The sum over the windows' pixels q of I_q dF_q (eq. 4 without rho_d) at p with normal n, the
// hemi-cube turned by `angle` about n. With `shafts` (plane windows, the tile rasterizer's
// scene), a window whose shaft has few triangles rasterizes only those, or nothing where none
// reaches above the tangent plane (render/direct/shaft_cache.h): the same sum, bit for bit, but
// where the tangent plane cuts the emitter (see there).
Rgb light_directed_gather(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const LightDirectedParams& params,
                          const Vec3& p, const Vec3& n, double angle, LightDirectedState& state,
                          RasterScratch& scratch, RasterStats& stats, LightDirectedCounts& counts,
                          const ShaftCache* shafts = nullptr, ShaftLookup* lookup = nullptr);

// Eq. (4)'s sum over one rasterized window (its target as the rasterizer left it). A plane
// window: a pixel is hidden when its centre sees a surface nearer than the emitter's plane (a
// pixel that straddles the outline with its centre outside takes the word of its nearest
// neighbours inside); the emitter's light is its exact form factor less, for each block of
// hidden pixels (runs along rows, merged down while their ends agree), the exact form factor
// of the part of its outline under the block. A point that sees the whole emitter gets exactly
// its form factor, a point in umbra exactly nothing; only occluders' outlines are sampled. A
// face window: the pixels that see the emitter count, with their rectangles' exact form
// factors.
Rgb sum_window(const EmitterWindow& w, const RasterTarget& target, const EmitterTable& emitters,
               LightDirectedState& state);

}  // namespace hcrt
