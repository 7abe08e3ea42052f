#pragma once
// Interreflection by radiosity (Cohen & Greenberg 1985), gathered through the same hemi-cubes
// as direct light (docs/rendering.md, "Interreflection").
//
// Pre-pass. Every scene triangle is cut into k x k congruent patches (k the same for all the
// triangles of a polygon, so that patch corners on shared edges coincide), each with two
// sides: side 0 faces the polygon's normal, side 1 away. At each patch side's centre a full
// hemi-cube is rasterized with triangle IDs (make_triangle_raster_scene); each pixel's delta
// form factor (exact) goes to the patch of the seen triangle that its depth puts the seen
// point in, which gives the row F_i of the form-factor matrix. Jacobi iterations
// of B = E + rho (D + F (B - E)), D the light straight from the emitters, run until no patch
// side's radiosity changes by more than `tolerance` times the largest reflected radiosity
// (B - E). Rows are independent, and each row's sum runs in a fixed order, so the solution is
// the same at any thread count.
//
// Interpolation. Each patch corner takes the area-weighted mean of the reflected radiosity
// (B - E) of the patch sides around it on its polygon; a point's value is the barycentric mix
// of its patch's three corners, so the radiosity is continuous across patches, not flat.
// Patch sides enclosed by a solid count only where no open one does (see solve_radiosity()).
//
// Final gather (see render/shading.cpp): at a shaded point a full hemi-cube of
// render.gather_hemicube sums, over its pixels, the delta form factor times the reflected
// radiosity of the seen point. Emitted light is left to direct light, so nothing counts twice.

#include <array>
#include <atomic>
#include <functional>
#include <span>
#include <vector>

#include "core/scene/scene.h"
#include "raster/stats.h"
#include "raster/visible_surface_processor.h"
#include "render/direct/delta_form_factors.h"
#include "render/direct/emitters.h"
#include "render/direct/hemicube.h"
#include "render/indirect/indirect_stats.h"
#include "render/indirect/patch_grid.h"
#include "render/indirect/row_partition.h"

namespace hcrt {

struct RadiosityParams {
    double patch_size = 1.0;  // a patch's edges are at most about this long (scene units)
    int hemicube = 32;        // n of the patches' hemi-cubes
    double tolerance = RenderSettings{}.radiosity_tolerance;  // of the largest reflected B
    int max_iterations = 10000;
    HemicubeParams offsets;  // the offset and near distance (absolute); n is `hemicube`
    FormFactorRule rule = FormFactorRule::exact;
    // The light arriving straight from the emitters at a patch side's centre p (normal n):
    // sum_q I_q dF_q, as the render's direct term computes it (light-directed, exact or
    // hemi-cube), called from any thread. Empty: the row's own hemi-cube pixels that see
    // emitters, sum_j F_ij E_j.
    std::function<Rgb(const Vec3& p, const Vec3& n)> direct;
    // Called with the fraction done, from one thread at a time; may be empty.
    std::function<void(double)> progress;
    // Once it is true the pre-pass stops and solve_radiosity throws RenderCancelled.
    const std::atomic<bool>* cancel = nullptr;
    // Split over the processes of an MPI job (render/indirect/row_partition.h): this one
    // builds and iterates only its share of the rows, and then holds the whole solution, the
    // same bits as one process, but only its own rows of F.
    RowSplit split;
};

// Each hemi-cube pixel's seen point, per unit of its depth's reciprocal: the local point is
// unit_point[f][k] / depth, in the faces' tile-major order (as the targets and the delta
// form factors).
struct HemicubePoints {
    int n = 0;
    std::array<std::vector<Vec3>, kHemicubeFaces> unit_point;
    // The same in float, one array per coordinate (for the final gather's SIMD lanes).
    std::array<std::array<std::vector<float>, 3>, kHemicubeFaces> unit_float;
};
HemicubePoints make_hemicube_points(int n);

// Per thread: the final gather's barycentric maps in the current gather's frame, made as its
// pixels first see each triangle. A pixel's point is eye + frame (d w), its unit point d times
// W = 1 / depth, so its barycentric coordinates are a + w (d . b) for each triangle's a and b.
struct GatherMaps {
    std::vector<uint32_t> stamp;  // per scene triangle: the gather its map was made for
    // The maps, in float (computed in double), kFloatMap floats a triangle: a_u, a_v, b_u,
    // b_v.
    static constexpr int kFloatMap = 8;
    std::vector<float> float_map;
    uint32_t gather = 0;
    Vec3 eye{0.0};
    Frame frame;
};

// The reflected radiosity each pixel of a hemi-cube sees, per face and channel, laid out as
// the faces' targets (tile-major).
struct SeenRadiosity {
    std::array<std::array<std::vector<float>, 3>, kHemicubeFaces> value;
};

// Per patch side (2 patch + side): emission E, reflectance rho and the solved radiosity B.
struct PatchSides {
    std::vector<Rgb> e, rho, b;
};

// Rows of the form-factor matrix F as (column, form factor), each its own exact-size array:
// built in parallel and used as they are, so that they are never held twice. In a split
// pre-pass (RowPartition) a part holds only its own rows; `direct` and `enclosed` are per
// patch side.
struct FormFactorEntry {
    uint32_t col;
    float value;
};
struct FormFactorRows {
    std::vector<std::vector<FormFactorEntry>> rows;
    // The light arriving straight from the emitters (RadiosityParams::direct): D of the row.
    std::vector<Rgb> direct;
    // Whether the side's hemi-cube sees only back faces: it is enclosed by a solid.
    std::vector<char> enclosed;  // (char: written from several threads)
    size_t entries = 0;          // non-zero entries, over all parts
};

class Radiosity {
  public:
    // The solution: `corner_value` holds the interpolated reflected radiosity per welded
    // corner and side (2 corner + side).
    Radiosity(const Scene& scene, PatchGrid grid, PatchSides sides, FormFactorRows rows,
              std::vector<Rgb> corner_value, RadiosityStats stats);

    // The reflected radiosity (B - E) of `side` of polygon `polygon` at x, a point on it.
    Rgb reflected(int polygon, int side, const Vec3& x) const;
    // The final gather's sum over hemi-cube faces already rasterized from maps.eye in
    // maps.frame with triangle IDs (make_triangle_raster_scene): dF times reflected() at the
    // point each pixel sees (unit point d, W = 1 / depth; see GatherMaps), the cell and
    // weights in float, so within float rounding of reflected().
    Rgb gathered(const std::array<RasterTarget, kHemicubeFaces>& faces, const DeltaFormFactors& dff,
                 const HemicubePoints& points, GatherMaps& maps) const;
    // The same values pixel by pixel, unweighted: what each pixel that sees something sees
    // (the others are left undefined).
    void seen_values(const std::array<RasterTarget, kHemicubeFaces>& faces,
                     const HemicubePoints& points, GatherMaps& maps, SeenRadiosity& out) const;
    size_t triangle_count() const { return m_grid.barycentric.size(); }
    const PatchGrid& grid() const { return m_grid; }

    // The patch of polygon `polygon` that holds x, a point on it.
    size_t patch_at(int polygon, const Vec3& x) const {
        std::array<uint32_t, 3> corners;
        std::array<double, 3> weights;
        return m_grid.locate(*m_scene, polygon, x, corners, weights);
    }
    // Per patch side (2 patch + side): emission, reflectance and the solved radiosity.
    size_t patch_count() const { return m_grid.patch_count(); }
    int patch_polygon(size_t patch) const { return m_grid.polygon[patch]; }
    Vec3 patch_centre(size_t patch) const { return m_grid.centre[patch]; }
    double patch_area(size_t patch) const { return m_grid.area[patch]; }
    Rgb radiosity(size_t patch, int side) const { return m_sides.b[2 * patch + side]; }
    Rgb emission(size_t patch, int side) const { return m_sides.e[2 * patch + side]; }
    Rgb reflectance(size_t patch, int side) const { return m_sides.rho[2 * patch + side]; }
    // The light arriving, H = D + F (B - E) of the row (D: straight from the emitters):
    // B = E + rho H. This and the two below read the row, so in a split pre-pass they hold
    // for the rows of this part only, and a solution restored from a checkpoint, which keeps
    // no rows, throws std::logic_error.
    Rgb incident(size_t patch, int side) const;
    // The sum of row F_i over the patch sides of `patches` (each as 2 patch + side).
    double form_factor(size_t patch, int side, const std::vector<uint32_t>& patches) const;
    // The sum of the whole row F_i: the share of the hemisphere that sees a patch.
    double form_factor_total(size_t patch, int side) const;
    const RadiosityStats& stats() const { return m_stats; }

    // The solution as numbers (a render's checkpoint keeps them): its statistics, every patch
    // side's B and every corner's value.
    std::vector<double> pack() const;

  private:
    const FormFactorRows& rows() const;

    const Scene* m_scene = nullptr;
    PatchGrid m_grid;
    PatchSides m_sides;
    FormFactorRows m_rows;
    // Per welded corner and side: the interpolated reflected radiosity.
    std::vector<Rgb> m_corner_value;
    // Per side and triangle grid corner (first_grid order): its welded corner's
    // m_corner_value in float, for gathered(): channel c of side s at grid corner g is
    // m_grid_float[3 (s G + g) + c], G the grid corners of all triangles.
    std::vector<float> m_grid_float;
    std::vector<uint32_t> m_area_mask;  // per scene triangle: all ones where it has area
    RadiosityStats m_stats;
};

// `vsp` writes each scene triangle's own index as its ID (over make_triangle_raster_scene).
Radiosity solve_radiosity(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const RadiosityParams& params);

// The solution pack() gave, for the same scene and patch size; throws std::runtime_error
// when the numbers do not fit that scene's patches. It keeps no form-factor rows.
Radiosity restore_radiosity(const Scene& scene, const EmitterTable& emitters, double patch_size,
                            std::span<const double> packed);

// The patch edge a scene's settings ask for (render.patch_size, or a twentieth of its
// diagonal), the patches solve_radiosity() makes of it, and a bound on the bytes its
// form-factor rows take while they are built: every patch side's hemi-cube pixels seeing
// distinct patch sides. Renders whose bound passes kMaxRadiosityBytes are refused.
double radiosity_patch_size(const Scene& scene);
size_t radiosity_patch_count(const Scene& scene, double patch_size);
double radiosity_bytes_bound(size_t patches, int hemicube);
// The same, expected: a row holds about 0.2 of its hemi-cube's pixels as distinct patch sides
// (as measured in the shipped scenes at n = 32), and at most half the sides.
double radiosity_bytes_estimate(size_t patches, int hemicube);
inline constexpr double kMaxRadiosityBytes = 4.0 * (1ull << 30);

// The final gather at p (normal n, the hemi-cube turned by `angle`): the sum over a full
// hemi-cube's pixels of dF times the reflected radiosity of the point each sees (eq. 4 for
// indirect light, without rho_d). `vsp` writes triangle IDs, as solve_radiosity's does.
Rgb gather_reflected_radiosity(const Radiosity& radiosity, const VisibleSurfaceProcessor& vsp,
                               const DeltaFormFactors& dff, const HemicubePoints& points,
                               const HemicubeParams& params, const Vec3& p, const Vec3& n,
                               double angle, HemicubeState& state, GatherMaps& maps,
                               RasterStats& stats);

// The same hemi-cube's pixels one by one: what each sees (Radiosity::seen_values()); the
// faces are left in state.faces.
void seen_reflected_radiosity(const Radiosity& radiosity, const VisibleSurfaceProcessor& vsp,
                              const HemicubePoints& points, const HemicubeParams& params,
                              const Vec3& p, const Vec3& n, double angle, HemicubeState& state,
                              GatherMaps& maps, RasterStats& stats, SeenRadiosity& out);

}  // namespace hcrt
