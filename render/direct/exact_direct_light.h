#pragma once
// The exact diffuse term of eq. (4): direct light from polygonal emitters without sampling.
//
// For a point p with normal n and each emitter polygon E (plane P):
//   1. keep the part of E above p's tangent plane;
//   2. every other triangle T can hide part of E only through its part strictly between p and
//      P; that part, clipped further to the pyramid from p through E, is projected centrally
//      from p onto P: its shadow on E;
//   3. the visible part of E is E minus the shadows (and minus what lies below the horizon),
//      computed by Clipper's polygon booleans in exact 64-bit integer arithmetic on a grid of
//      1e-12 of the emitter's size; its form factor from p is Lambert's contour formula summed
//      over outer rings minus holes.
// The result is sum_E I_E F_E, I_E the emission of the side p sees (0 for a back face unless
// the emitter is two-sided). Triangles are culled with a BVH against each pyramid, so a point
// costs about the occluders that matter, not the scene's size.

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/bvh.h"
#include "core/scene/scene.h"

namespace ClipperLib {
struct IntPoint;
}

namespace hcrt {

class ExactDirectLight {
  public:
    explicit ExactDirectLight(const Scene& scene);

    // sum over emitters of I_E times the form factor of E's visible part.
    Rgb irradiance(const Vec3& p, const Vec3& n) const;

    // The form factor of the part of emitter polygon `polygon` that p sees (either side).
    double visible_form_factor(int polygon, const Vec3& p, const Vec3& n) const;

    // The same when at most `budget` triangles can hide part of it (those whose boxes meet the
    // pyramid from p through it, between p and its plane: the cost of the exact term), and a
    // negative value, at the cost of finding them, when more can. render.integrator = auto
    // chooses by this.
    double visible_form_factor_within(int polygon, const Vec3& p, const Vec3& n,
                                      size_t budget) const;

    // Boolean operations that failed (counted, never hidden); 0 in every test scene.
    uint64_t failures() const { return m_failures.load(); }

  private:
    struct Emitter {
        int polygon = 0;
        Frame frame;                // t, b span the plane; n is the polygon's normal
        Vec3 origin{0.0};           // a point of the plane
        std::vector<Vec2> outline;  // the polygon in (t, b) coordinates, counter-clockwise
        Rgb front{0.0}, back{0.0};
    };

    struct EmitterView;

    double emitter_form_factor(const Emitter& e, const Vec3& p, const Vec3& n,
                               size_t budget = SIZE_MAX) const;
    // The stages of emitter_form_factor(): E seen from p (false where none of it is above the
    // tangent plane), the triangles that may hide it (false past the budget), their shadows
    // on its plane, and the form factor of the rest.
    bool view_emitter(const Emitter& e, const Vec3& p, const Vec3& n, EmitterView& v) const;
    bool hiding_candidates(const Emitter& e, const EmitterView& v, const Vec3& p, const Vec3& n,
                           size_t budget, std::vector<uint32_t>& candidates) const;
    void add_shadows(const EmitterView& v, const Vec3& p, const std::vector<uint32_t>& candidates,
                     std::vector<std::vector<ClipperLib::IntPoint>>& hidden) const;
    double visible_part(const EmitterView& v, const Vec3& p, const Vec3& n,
                        const std::vector<std::vector<ClipperLib::IntPoint>>& hidden) const;

    const Scene& m_scene;
    std::vector<Emitter> m_emitters;
    std::vector<int> m_emitter_of_polygon;
    Bvh m_bvh;  // over scene triangles
    mutable std::atomic<uint64_t> m_failures{0};
};

}  // namespace hcrt
