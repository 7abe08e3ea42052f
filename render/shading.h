#pragma once
// Shading: the radiance leaving a surface point, eq. (4) and (5) of Meyer 1990, on a render's
// shared context and a thread's state (render/render_context.h).

#include <cstdint>

#include "core/scene/surface.h"
#include "render/render_context.h"

namespace hcrt {

// Random-number dimensions of a sample (core/random.h).
inline constexpr uint32_t kDimJitterX = 0;
inline constexpr uint32_t kDimJitterY = 1;
inline constexpr uint32_t kDimOrientation = 2;
inline constexpr uint32_t kDimFrustumOrientation = 3;

// The radiance leaving `hit` back along `ray_dir` (which points at the surface). `depth`
// counts the reflections so far; `key` identifies the sample for its random numbers.
Rgb shade(const RenderContext& ctx, ThreadState& ts, const SurfaceHit& hit, const Vec3& ray_dir,
          int depth, uint64_t key);

// The irradiance sum of eq. (4) (without rho_d) at p with normal n: from the hemi-cube, or
// from the exact integrator.
Rgb gather_direct_light(const RenderContext& ctx, ThreadState& ts, const Vec3& p, const Vec3& n,
                        double angle);

}  // namespace hcrt
