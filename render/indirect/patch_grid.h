#pragma once
// The radiosity pre-pass's patches (docs/rendering.md, "Interreflection"): every scene
// triangle is cut into k x k congruent patches, k the same for all the triangles of a polygon
// (its longest triangle edge over the patch size, rounded up), so that patch corners on
// shared edges coincide. Each patch has two sides: side 0 faces the polygon's normal, side 1
// away; a patch side is numbered 2 patch + side.
//
// A triangle's grid corners are (s, t), s + t <= k, row by row in t; row t = j of its patches
// holds 2 (k - j) - 1 of them, the lower ones of cells (i, j) at 2 i and the upper ones at
// 2 i + 1. Corners at the same place on the same polygon are welded into one, which the
// corner values of the solution are kept by.
//
// Small polygons (a mesh's triangles, the facets of a sphere) are grouped instead: a polygon
// whose longest edge is under the patch size and whose area is under kGroupArea of a patch's
// joins the group of its object, material, cell of a grid of the patch size (by its centroid)
// and the axis its normal is nearest; each group is one patch (k = 1 for its triangles), whose
// hemi-cube stands at the centroid of the member nearest the group's centroid. A group's
// corners are welded over the group's object and normal axis, so the radiosity of a mesh is
// interpolated across its triangles, and a mesh of 70,000 triangles takes a few thousand
// patches, not 70,000.

#include <array>
#include <cstdint>
#include <vector>

#include "core/scene/scene.h"

namespace hcrt {

// The most patches along a triangle's edge: k x k patches a triangle.
inline constexpr int kMaxSubdivision = 64;
// Polygons smaller than this share of a patch's area (patch_size^2) are grouped.
inline constexpr double kGroupArea = 0.125;
// Groups are cells of a grid of this share of the patch size: about the area of a patch
// (patch_size^2 / 2).
inline constexpr double kGroupCell = 0.7;
// A group's direct light is the mean over this many of its members at most.
inline constexpr int kGroupSamples = 16;

// Corners of a triangle's k x k grid: (s, t), s + t <= k, row by row in t.
inline uint32_t grid_index(int k, int s, int t) {
    return static_cast<uint32_t>(t * (k + 1) - t * (t - 1) / 2 + s);
}
inline uint32_t grid_size(int k) {
    return static_cast<uint32_t>((k + 1) * (k + 2) / 2);
}
// Patch (i, j, upper) of a triangle's grid, counted from the triangle's first.
inline uint32_t patch_index(int k, int i, int j, bool upper) {
    return static_cast<uint32_t>(j * (2 * k - j) + 2 * i + (upper ? 1 : 0));
}
// The grid corners of patch (i, j, upper), as (s, t).
inline std::array<std::array<int, 2>, 3> patch_corners(int i, int j, bool upper) {
    if (upper) return {{{i + 1, j + 1}, {i, j + 1}, {i + 1, j}}};
    return {{{i, j}, {i + 1, j}, {i, j + 1}}};
}

// The cell of a triangle's k x k grid that holds barycentric (b1, b2), which half of it, and
// the coordinates within the cell. (Radiosity::gathered() does the same in float, a SIMD
// vector of pixels at a time.)
struct CellIndex {
    int i = 0, j = 0;
    bool upper = false;
    double fs = 0.0, ft = 0.0;
};
CellIndex cell_index(int k, double b1, double b2);

// k for polygon p: its longest triangle edge over the patch size, rounded up.
int polygon_subdivision(const Scene& scene, int p, double patch_size);

struct PatchGrid {
    // Per scene triangle: its subdivision, first patch and first grid corner.
    std::vector<int> k;
    std::vector<uint32_t> first_patch, first_grid;
    std::vector<uint32_t> grid_corner;  // triangle grid corner -> welded corner
    uint32_t corner_count = 0;          // welded corners
    // Per scene triangle: x's barycentric coordinates are dot(x - origin, u) and (.., v).
    struct BarycentricMap {
        Vec3 origin{0.0}, u{0.0}, v{0.0};
        bool valid = false;  // false for a triangle of no area
    };
    std::vector<BarycentricMap> barycentric;
    // Per patch: the polygon whose plane its hemi-cube stands on (a group's member nearest
    // its centroid), the hemi-cube's place and the patch's area.
    std::vector<int> polygon;
    std::vector<Vec3> centre;
    std::vector<double> area;
    // Per scene triangle: its area over its k x k cells' (a group's patch has several
    // triangles, each weighing its own area at its corners).
    std::vector<double> cell_area;
    // Where a patch's direct light is sampled: a group's at up to kGroupSamples of its members
    // (their centroids, spread through the group), each weighing the area of the members it
    // stands for; any other patch's at its centre alone (no entries). Patch i's samples are
    // samples[sample_first[i] .. sample_first[i + 1]).
    struct Sample {
        int polygon;
        Vec3 point;
        double weight;
    };
    std::vector<uint32_t> sample_first;
    std::vector<Sample> samples;

    size_t patch_count() const { return polygon.size(); }
    // The patch of scene triangle `triangle` that holds barycentric (b1, b2), and the point's
    // weights at its three corners (welded corners).
    size_t cell(int triangle, double b1, double b2, std::array<uint32_t, 3>& corners,
                std::array<double, 3>& weights) const;
    // The same for x, a point on polygon `polygon`, on the polygon's triangle that holds it.
    size_t locate(const Scene& scene, int polygon, const Vec3& x, std::array<uint32_t, 3>& corners,
                  std::array<double, 3>& weights) const;
    // visit(patch, welded corners, area) for every cell of every triangle's grid, triangle by
    // triangle: its patch, its corners and its area.
    template <typename Visit>
    void for_each_patch(Visit&& visit) const;
};

PatchGrid make_patch_grid(const Scene& scene, double patch_size);
// The patches make_patch_grid() would make, counted without making them.
size_t patch_grid_size(const Scene& scene, double patch_size);

template <typename Visit>
void PatchGrid::for_each_patch(Visit&& visit) const {
    for (size_t t = 0; t < k.size(); ++t) {
        const int kt = k[t];
        for (int j = 0; j < kt; ++j) {
            for (int i = 0; i < kt - j; ++i) {
                for (const bool upper : {false, true}) {
                    if (upper && i + j > kt - 2) continue;
                    std::array<uint32_t, 3> corners;
                    int n = 0;
                    for (const auto& [s, u] : patch_corners(i, j, upper))
                        corners[n++] = grid_corner[first_grid[t] + grid_index(kt, s, u)];
                    visit(size_t{first_patch[t] + patch_index(kt, i, j, upper)}, corners,
                          cell_area[t]);
                }
            }
        }
    }
}

}  // namespace hcrt
