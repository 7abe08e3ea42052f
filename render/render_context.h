#pragma once
// What a render shares between its threads (RenderContext: the scene's copies for the
// rasterizer and the ray caster, the emitters, the delta form factors, the frusta) and what
// each thread owns (ThreadState: its hemi-cube, frustum and item-buffer targets, its sample
// lattice and its counters).

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/scene/ray_caster.h"
#include "raster/visible_surface_processor.h"
#include "render/direct/hemicube.h"
#include "render/direct/light_directed.h"
#include "render/direct/reflection_frustum.h"
#include "render/direct/shaft_cache.h"
#include "render/indirect/irradiance_cache.h"
#include "render/indirect/radiosity.h"
#include "render/render_stats.h"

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
    LightDirectedParams light_directed;       // used when settings.light_directed
    std::unique_ptr<ShaftCache> shafts;       // plane windows with the tile rasterizer
    std::vector<ReflectionFrustum> frusta;    // per material; k = 0 where not specular
    std::unique_ptr<ExactDirectLight> exact;  // set for render.integrator = exact
    // Set for render.indirect = radiosity: the scene for its hemi-cubes, with each triangle's
    // index as its ID (`raster` is the same scene with polygon IDs), the solution, and the
    // final gather's hemi-cube.
    RasterScene gather_raster;
    std::unique_ptr<VisibleSurfaceProcessor> gather_vsp;
    std::unique_ptr<Radiosity> radiosity;
    HemicubeParams gather;
    const DeltaFormFactors* gather_dff = nullptr;
    HemicubePoints gather_points;
    // Set for render.irradiance_cache (with radiosity): the final gather's records.
    std::unique_ptr<IrradianceCache> irradiance;
};

// The pre-pass's progress callback, cancel flag and split (see RenderOptions); the first two
// may be empty.
struct PrepassHooks {
    std::function<void(double)> progress;
    const std::atomic<bool>* cancel = nullptr;
    // The pre-pass split over the processes of an MPI job (RadiosityParams).
    int part = 0, parts = 1;
    std::function<void(std::vector<double>&, const std::vector<int>&)> share;
    // A checkpoint's pre-pass (what `save` was given), used instead of solving it again; and
    // where a pre-pass just solved is given (both may be empty).
    const std::vector<double>* restored = nullptr;
    std::function<void(const std::vector<double>&)> save;
};

std::unique_ptr<RenderContext> make_render_context(const Scene& scene, VspKind vsp,
                                                   const PrepassHooks& hooks = {});

struct ThreadState {
    HemicubeState hemicube;
    GatherMaps gather_maps;  // render.indirect = radiosity
    LightDirectedState light_directed;
    ShaftLookup shafts;
    std::array<RasterTarget, 1> frustum;
    RasterTarget item_buffer;
    std::vector<Rgb> lattice;  // adaptive supersampling: samples of the current box
    std::vector<uint8_t> lattice_done;
    std::vector<uint32_t> frustum_ids;  // scratch for nested frusta
    RenderStats stats;
};

}  // namespace hcrt
