#pragma once
// Shading: what a render shares between threads (RenderContext), what each thread owns
// (ThreadState), and the radiance leaving a surface point, eq. (4) and (5) of Meyer 1990.

#include <array>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/ray_caster.h"
#include "core/surface.h"
#include "raster/visible_surface_processor.h"
#include "render/hemicube.h"
#include "render/integrator.h"
#include "render/reflection_frustum.h"

namespace hcrt {

class ExactDirectLight;

struct RenderContext {
    explicit RenderContext(const Scene& s);
    ~RenderContext();

    const Scene& scene;
    RenderSettings settings;
    CameraFrame camera;
    RasterScene raster;
    RayCaster caster;
    std::unique_ptr<VisibleSurfaceProcessor> vsp;
    EmitterTable emitters;
    const DeltaFormFactors* dff = nullptr;
    HemicubeParams hemicube;
    std::vector<ReflectionFrustum> frusta;    // per material; k = 0 where not specular
    std::unique_ptr<ExactDirectLight> exact;  // set for render.integrator = exact
};

std::unique_ptr<RenderContext> make_render_context(const Scene& scene, VspKind vsp);

struct ThreadState {
    HemicubeState hemicube;
    std::array<RasterTarget, 1> frustum;
    RasterTarget item_buffer;
    std::vector<Rgb> lattice;  // adaptive supersampling: samples of the current box
    std::vector<uint8_t> lattice_done;
    std::vector<uint32_t> frustum_ids;  // scratch for nested frusta
    RenderStats stats;
};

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
