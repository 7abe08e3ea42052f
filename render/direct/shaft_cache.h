#pragma once
// Shafts: the triangles that can hide an emitter from anywhere in a small box of space, for
// light-directed plane windows (render/direct/light_directed.h).
//
// A plane window's sum reads only pixels of its band, those within about a pixel of the
// emitter's outline on its plane, and only what their centre rays meet before the plane (see
// sum_window()). So for every eye in a box A the triangles that can matter are those that meet
// the convex hull of A and of the emitter grown in its plane by a pixel's reach (the shaft,
// Haines and Wallace 1991): every other triangle leaves every pixel that counts as it was.
// Space is cut into a grid of cubes; per cube and emitter the cache keeps the triangles that
// meet the shaft as a RasterScene of their own (raster/raster_scene.h
// make_raster_subscene(), bit-identical vertices), built on first use by whichever thread
// needs it. A window rasterizes that scene instead of the whole one, and a window whose shaft
// holds nothing above the eye's tangent plane is not rasterized at all: the eye sees the whole
// emitter, whose light is then its exact form factor, as the sum would have found.
//
// A closed solid (every edge of its triangles shared by two of them, in opposite directions,
// wound outward) hides from an eye outside it only by the triangles that face the eye: a ray
// enters it through one of those first. So where a cube lies outside a solid's bounding box,
// the solid's triangles whose planes have the whole cube behind them are left out of the
// cube's shafts.
//
// So the sums are the whole scene's, bit for bit, with one exception: where the eye's tangent
// plane cuts the emitter, a pixel whose centre lies within rasterization's rounding of that
// plane may see a triangle just below it in the whole scene (FaceView::keep culls such
// triangles only where the rasterizer tests vertices), while its shaft has none; the windows'
// sums then differ, by at most 2.4e-4 of that window's light in the shipped scenes.
//
// Each entry is a function of its cube and emitter alone, so images do not depend on which
// thread built what, or in which order. Past a memory budget entries are built and dropped
// per use instead of kept (slower, the same result).

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "core/scene/scene.h"
#include "raster/raster_scene.h"
#include "render/direct/emitters.h"
#include "render/direct/light_directed.h"

namespace hcrt {

// Shafts holding more triangles than this rasterize the whole scene instead (its hierarchy
// culls as well, with no copy to build and keep).
inline constexpr size_t kMaxShaftTriangles = 512;
// Objects of at most this many triangles are tested for being closed solids.
inline constexpr int kMaxSolidTriangles = 4096;
// Grid cubes per scene bounding-box diagonal.
inline constexpr double kShaftGridPerDiagonal = 64.0;
// Bytes kept at most (the shipped scenes keep 2 to 12 MB).
inline constexpr size_t kShaftCacheBudget = size_t{64} << 20;
// Entries built past the budget that each thread keeps, and a bound on one entry's bytes (a
// shaft of kMaxShaftTriangles: its corners, vertices, indices, IDs, clusters and hierarchy).
inline constexpr size_t kUnkeptShafts = 8;
inline constexpr size_t kMaxShaftBytes = kMaxShaftTriangles * 256;

struct Shaft {
    bool whole_scene = false;   // too many triangles: rasterize the whole scene
    std::vector<Vec3> corners;  // the triangles' vertices, three each (relative to the centre)
    std::vector<uint32_t> ids;  // the triangles' raster IDs, one each
    RasterScene scene;          // the same triangles
    size_t bytes() const;
};

// Shafts of more than this many triangles are not tested by ShaftCache::settle(): in the
// shipped scenes almost every window it settles has a shaft of at most 16 triangles, while
// larger shafts rarely settle and cost more to test than to rasterize.
inline constexpr size_t kMaxSettleTriangles = 32;

// Polygons of at most this many vertices can settle a window's umbra alone.
inline constexpr int kMaxOccluderVertices = 16;

// Per-thread memory of ShaftCache::settle().
struct ShaftSettleScratch {
    std::vector<Vec2> sorted, hull, grown, flat;
    std::vector<Vec3> sides, far_corners;
};

// Per-thread memory of one cache: recent lookups, and the last entries built past the
// budget, which only this lookup keeps (so that a thread that keeps meeting the same cubes,
// as neighbouring pixels do, does not build their shafts again each time).
struct ShaftLookup {
    struct Slot {
        uint64_t cube = ~uint64_t{0};
        uint32_t emitter = 0;
        const Shaft* shaft = nullptr;
    };
    std::array<Slot, 64> recent;
    struct Unkept {
        uint64_t cube = ~uint64_t{0};
        uint32_t emitter = 0;
        std::unique_ptr<Shaft> shaft;
    };
    std::array<Unkept, kUnkeptShafts> unkept;  // replaced in turn
    size_t next_unkept = 0;
    size_t builds = 0;                // shafts this lookup has built
    std::vector<uint32_t> triangles;  // scratch of build()
    std::vector<Vec3> corners;
    std::vector<uint32_t> ids;
    ShaftSettleScratch settle;  // scratch of settle()
};

// What a plane window's shaft settles without rasterizing (see ShaftCache::settle()).
enum class ShaftVerdict { rasterize, clear, umbra };

struct SettleView;

class ShaftCache {
  public:
    ShaftCache(const Scene& scene, const RasterScene& raster, const EmitterTable& emitters,
               const LightDirectedParams& params, size_t budget = kShaftCacheBudget);
    ~ShaftCache();

    // The shaft of emitter e for eyes in the cube that holds `eye` (world coordinates); valid
    // until the next call with the same `lookup`.
    const Shaft& find(uint32_t e, const Vec3& eye, ShaftLookup& lookup) const;
    // Whether any of the shaft's triangles reaches above the plane through `eye` with normal
    // n: if none does, a window's pixels that count all see the emitter.
    bool reaches_above(const Shaft& shaft, const Vec3& eye, const Vec3& n) const;
    // What the shaft's triangles, projected from the eye onto the emitter's plane, say of plane
    // window `w` (its outline `outline`, its eye `eye` in world coordinates and its `frame`),
    // where the tangent plane does not cut the emitter:
    // - `clear` where no triangle's part between the eye and the plane comes within 0.75 of a
    //   pixel of the outline: no pixel that counts sees an occluder, and the sum is the exact
    //   form factor;
    // - `umbra` where one of the shaft's polygons, flat and convex, lies wholly between the
    //   tangent plane and the emitter's plane and covers the outline grown by 0.75 of a pixel
    //   (the centres of the band's pixels lie within sqrt(2) / 2 of it, and the shaft holds
    //   every triangle within that reach): every pixel that counts is hidden, and the sum is 0;
    // - `rasterize` otherwise.
    // Both verdicts are given only with margins above the float rounding of the rasterized
    // vertices, so they are what the window's sum would find, bit for bit, wherever the
    // rasterizer places triangles to within a fraction of a pixel. (Where it cannot, for
    // triangles within about 1e-4 of the eye in a window seen at a grazing angle, `clear`
    // is the exact geometry's answer.)
    ShaftVerdict settle(const Shaft& shaft, const EmitterWindow& w, std::span<const Vec2> outline,
                        const Vec3& eye, const Frame& frame, ShaftSettleScratch& scratch) const;

    double cube_size() const { return m_cube; }
    size_t entries() const { return m_entries.load(); }
    size_t bytes() const { return m_bytes.load(); }

    // The shaft of emitter e for the cube with the given corner (world coordinates), built
    // (exposed for tests).
    Shaft build(uint32_t e, const Vec3& lo, ShaftLookup& scratch) const;

  private:
    struct Table;
    // The shaft's points for emitter e and the cube [lo, hi] (relative to the raster scene's
    // centre): the cube's 8 corners, then the emitter's bounding rectangle in its plane (along
    // its longest edge), grown by its margin.
    std::array<Vec3, 12> shaft_points(uint32_t e, const Vec3& lo, const Vec3& hi) const;
    // Whether polygon `poly` (flat and strictly convex) hides every pixel of window w that
    // counts (see settle()).
    bool covers_outline(int poly, const EmitterWindow& w, std::span<const Vec2> outline,
                        const Vec3& eye, const SettleView& view, std::vector<Vec2>& flat) const;
    const Scene& m_scene;
    const RasterScene& m_raster;
    const EmitterTable& m_emitters;
    size_t m_budget;
    double m_cube = 1.0;
    Vec3 m_origin{0.0};
    std::vector<double> m_margin;         // per emitter, in its plane
    std::vector<int> m_object_of_id;      // per raster ID
    std::vector<double> m_occluder_area;  // per polygon (see the constructor)
    // Per object, whether it is a closed solid, and its bounds (relative to the raster
    // scene's centre), found on first need.
    std::unique_ptr<std::once_flag[]> m_solid_once;
    std::unique_ptr<uint8_t[]> m_solid;
    std::unique_ptr<Aabb[]> m_solid_bounds;
    // Whether `object` is a closed solid that lies wholly outside the box [lo, hi].
    bool solid_apart(int object, const Vec3& lo, const Vec3& hi) const;
    std::unique_ptr<Table> m_table;
    mutable std::atomic<size_t> m_entries{0}, m_bytes{0};
};

}  // namespace hcrt
