#pragma once
// The irradiance cache over the final gather (Ward, Rubinstein & Clear 1988; gradients after
// Ward & Heckbert 1992; docs/rendering.md, "The irradiance cache").
//
// Indirect light varies slowly over a surface, so the final gather's hemi-cube is rasterized
// in full only at sparse points, the records, and interpolated between them. A record holds,
// at its point p_i with normal n_i, the gathered sum E_i = sum dF (B - E) of the radiosity
// solution (indirect light, without rho_d), its harmonic mean distance R_i to what its
// hemi-cube sees, and the gradients of E under a rotation of the normal and a translation of
// the point, both found from the hemi-cube's own pixels and depths:
//   rotation     d E = (n_i x n) . grad_r,  grad_r = sum_j B_j (dw_j / pi) (n_i x w_j);
//   translation  d E = (p - p_i) . grad_t,  grad_t = -sum_e (B_a - B_b) cos(theta_e) l_e m_e
//                                                     / (pi min(r_a, r_b)),
// the second over the edges e between neighbouring pixels a and b (m_e the unit direction
// from a to b across the edge, l_e its angular length): a translation moves each edge as the
// nearer of the two surfaces moves, which trades the solid angle of one pixel's radiosity
// for the other's.
//
// A shaded point (p, n) takes the records whose error estimate
//   eps_i = |p - p_i| / R_i + sqrt(1 - n . n_i)
// is below the accuracy a (render.irradiance_accuracy), and lies near each record's tangent
// plane (no step or contact between them), with weight w_i = 1 - eps_i / a, which falls to 0
// at the edge of the record's reach, so values are continuous there:
//   E(p, n) = sum w_i (E_i + (n_i x n) . grad_r,i + (p - p_i) . grad_t,i) / sum w_i.
// A crease (normals apart by more than the accuracy allows) or a step is never crossed.
// Points whose weights sum below kMinCoverage gather in full, as without the cache.
//
// Placement is a pass of its own before shading, on the image's lattice, so the records (and
// the image) do not depend on thread timing or the number of processes: level 0 puts a
// record at every point of a lattice of spacing render.irradiance_max_spacing pixels; each
// finer level, halving the spacing down to render.irradiance_min_spacing, puts one at its new
// lattice points whose surface the coarser levels' records do not cover (weights below
// kPlaceCoverage) or cover with values that disagree by more than the accuracy. A record's
// reach a R_i is clamped to between 1.5 and 2 times the spacing range in the image's pixels
// at its depth, limited by its translation gradient (R_i <= E_i / |grad_t|), and by its
// neighbours (R_i <= R_j + |p_i - p_j|, Krivanek et al. 2006).

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/bvh.h"
#include "core/camera.h"
#include "core/scene/ray_caster.h"
#include "core/scene/scene.h"
#include "raster/stats.h"
#include "raster/visible_surface_processor.h"
#include "render/direct/delta_form_factors.h"
#include "render/direct/hemicube.h"
#include "render/indirect/indirect_stats.h"
#include "render/indirect/radiosity.h"
#include "render/indirect/row_partition.h"

namespace hcrt {

// The hemi-cube pixels' geometry the gradients need, for one resolution n, over all five
// faces' pixels in one row-major index: face f's pixel (i, j) is offset[f] + j n + i, and
// the arrays are padded with zeros past the last face, so a SIMD vector read at any pixel, or
// n pixels on, stays inside them.
struct GradientTable {
    int n = 0;
    std::array<size_t, kHemicubeFaces + 1> offset{};
    size_t padded = 0;                       // the arrays' length
    std::vector<uint32_t> target_index;      // the pixel in its face's target (tile-major)
    std::vector<float> form_factor;          // the delta form factors
    std::vector<float> distance;             // |unit point|: a pixel's distance is this / depth
    std::array<std::vector<float>, 2> turn;  // dw / pi (n x w) (its z is 0), local frame
    // The weight cos(theta_e) l_e m_e / pi of the edge between a pixel and the next one along
    // its row (along_u) and its column (along_v) on the same face, 0 where there is none.
    std::array<std::vector<float>, 3> along_u, along_v;
    // Edges across the seams between faces.
    struct Edge {
        uint32_t a, b;
        Vec3 weight;
    };
    std::vector<Edge> seams;
};
GradientTable make_gradient_table(int n, FormFactorRule rule);

// A hemi-cube's gathered sum and gradients, in its local frame, from each pixel's reflected
// radiosity (per channel) and inverse distance (0 where it sees nothing), in the table's
// index.
struct GatherGradients {
    Rgb sum{0.0};
    std::array<Vec3, 3> rotation{}, translation{};  // per channel
    double harmonic_distance = 0.0;                 // kInfinity when nothing is seen
};
GatherGradients gather_gradients(const GradientTable& table,
                                 const std::array<std::vector<float>, 3>& value,
                                 const std::vector<float>& inverse_distance);

struct IrradianceRecord {
    Vec3 p{0.0}, n{0.0, 0.0, 1.0};  // on the surface, and its shading normal
    Rgb e{0.0};
    std::array<Vec3, 3> rotation{}, translation{};  // per channel, world frame
    double radius = 0.0;                            // R_i, clamped
};

struct IrradianceCacheParams {
    double accuracy = RenderSettings{}.irradiance_accuracy;     // a
    int min_spacing = RenderSettings{}.irradiance_min_spacing;  // image pixels, powers of two
    int max_spacing = RenderSettings{}.irradiance_max_spacing;
    int hemicube = RenderSettings{}.irradiance_hemicube;  // n of the records' gathers
    HemicubeParams offsets;                               // the offset and near distance (absolute)
    FormFactorRule rule = FormFactorRule::exact;
    // Called with the fraction done, from one thread at a time; may be empty.
    std::function<void(double)> progress;
    const std::atomic<bool>* cancel = nullptr;
    // The records' gathers split over the processes of an MPI job, as the pre-pass's rows.
    RowSplit split;
};

class IrradianceCache {
  public:
    static constexpr double kMinCoverage = 0.1;
    static constexpr double kPlaceCoverage = 0.5;

    IrradianceCache(double accuracy, std::vector<IrradianceRecord> records);
    // Each record's radius no more than R_j + |p_i - p_j| for the records j within its reach
    // (Krivanek et al. 2006), for the records from `first` on, from the radii as they were.
    void clamp_to_neighbours(size_t first);

    // The interpolated sum at p (normal n), or false where the records' weights sum below
    // kMinCoverage.
    bool interpolate(const Vec3& p, const Vec3& n, Rgb& value) const;
    // The weights' sum at (p, n), and the spread of the records' estimates there (largest
    // less smallest, per channel, over the mean's largest channel; 0 for one record).
    double coverage(const Vec3& p, const Vec3& n, double* spread = nullptr) const;

    const std::vector<IrradianceRecord>& records() const { return m_records; }
    double accuracy() const { return m_accuracy; }
    IrradianceCacheStats stats;

  private:
    // visit(record, weight) for every record that reaches (p, n).
    template <typename Visit>
    void for_each_valid(const Vec3& p, const Vec3& n, Visit&& visit) const;
    // visit(record) for every record whose reach's box meets the cube of half side `radius`
    // about p.
    template <typename Visit>
    void for_each_near(const Vec3& p, double radius, Visit&& visit) const;

    double m_accuracy = 0.2;
    std::vector<IrradianceRecord> m_records;
    Bvh m_bvh;  // over the records' reach, a R_i
};

// Per thread: what making a record uses.
struct RecordScratch {
    HemicubeState hemicube;
    GatherMaps maps;
    SeenRadiosity seen;
    std::array<std::vector<float>, 3> value;
    std::vector<float> inverse_distance;
};

// A record at p (normal n): a full gather hemi-cube of params.hemicube, not turned.
// `pixel` is the size of an image pixel at p; the radius is clamped as placement does.
IrradianceRecord make_irradiance_record(const Radiosity& radiosity,
                                        const VisibleSurfaceProcessor& vsp,
                                        const HemicubePoints& points, const GradientTable& table,
                                        const IrradianceCacheParams& params, const Vec3& p,
                                        const Vec3& n, double pixel, RecordScratch& scratch,
                                        RasterStats& stats);

// Records placed over the whole frame of `camera` (a crop renders the same pixels as the
// full image). `diffuse(polygon)` says whether a surface takes indirect light.
IrradianceCache place_irradiance_records(const Scene& scene, const CameraFrame& camera,
                                         const RayCaster& caster, const Radiosity& radiosity,
                                         const VisibleSurfaceProcessor& vsp,
                                         const IrradianceCacheParams& params);

// The cache as numbers (a render's checkpoint keeps them): its accuracy, statistics and
// records; and the same cache again from them (std::runtime_error where they are not such).
std::vector<double> pack_irradiance_cache(const IrradianceCache& cache);
IrradianceCache restore_irradiance_cache(std::span<const double> packed);

}  // namespace hcrt
