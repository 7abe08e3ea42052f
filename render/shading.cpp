#include "render/shading.h"

#include <tbb/enumerable_thread_specific.h>

#include <span>
#include <stdexcept>

#include "core/random.h"
#include "render/direct/exact_direct_light.h"

namespace hcrt {
namespace {

// With the irradiance cache, the share of the pre-pass's progress that is radiosity's.
constexpr double kRadiosityShare = 0.7;

// The pre-passes' solution as one list of numbers: the radiosity solution's count, its
// numbers, then the irradiance cache's (none without the cache).
std::vector<double> pack_prepass(const RenderContext& ctx) {
    std::vector<double> radiosity = ctx.radiosity->pack();
    std::vector<double> v{double(radiosity.size())};
    v.insert(v.end(), radiosity.begin(), radiosity.end());
    if (ctx.irradiance) {
        const std::vector<double> cache = pack_irradiance_cache(*ctx.irradiance);
        v.insert(v.end(), cache.begin(), cache.end());
    }
    return v;
}

void restore_prepass(RenderContext& ctx, const std::vector<double>& packed, double patch_size) {
    const std::span<const double> all(packed);
    const size_t radiosity = all.empty() ? 0 : static_cast<size_t>(std::max(0.0, all[0]));
    if (all.empty() || !(all[0] < double(all.size())))
        throw std::runtime_error("the checkpoint's pre-pass is damaged");
    ctx.radiosity = std::make_unique<Radiosity>(
        restore_radiosity(ctx.scene, ctx.emitters, patch_size, all.subspan(1, radiosity)));
    const std::span<const double> cache = all.subspan(1 + radiosity);
    if (ctx.scene.render.irradiance_cache) {
        ctx.irradiance = std::make_unique<IrradianceCache>(restore_irradiance_cache(cache));
    } else if (!cache.empty()) {
        throw std::runtime_error("the checkpoint's pre-pass is damaged");
    }
}

}  // namespace

RenderContext::RenderContext(const Scene& s) : scene(s), caster(s) {}
RenderContext::~RenderContext() = default;

std::unique_ptr<RenderContext> make_render_context(const Scene& scene, VspKind vsp,
                                                   const PrepassHooks& hooks) {
    auto ctx = std::make_unique<RenderContext>(scene);
    ctx->settings = scene.render;
    ctx->camera = make_camera_frame(scene.camera);
    ctx->emitters = make_emitter_table(scene);
    auto make_vsp = [vsp](const RasterScene& raster) -> std::unique_ptr<VisibleSurfaceProcessor> {
        if (vsp == VspKind::embree) return make_embree_vsp(raster);
        return std::make_unique<TileRasterizerVsp>(raster);
    };
    const bool radiosity = scene.render.indirect == IndirectKind::radiosity;
    if (radiosity) {
        // Radiosity's hemi-cubes name the triangle each pixel sees; the rest of the render
        // sees the same triangles under their polygons' IDs.
        ctx->gather_raster = make_triangle_raster_scene(scene);
        std::vector<uint32_t> id_of_triangle(scene.triangles.size());
        for (size_t t = 0; t < scene.triangles.size(); ++t)
            id_of_triangle[t] = ctx->emitters.raster_id[scene.triangles[t].polygon];
        ctx->raster = remap_raster_ids(ctx->gather_raster, id_of_triangle);
        ctx->gather_vsp = make_vsp(ctx->gather_raster);
    } else {
        ctx->raster = make_raster_scene(scene, ctx->emitters.raster_id);
    }
    ctx->vsp = make_vsp(ctx->raster);
    ctx->dff = &shared_delta_form_factors(scene.render.hemicube, scene.render.form_factors);
    const double diagonal = std::max(scene.bounds.diagonal(), 1e-300);
    ctx->hemicube.n = scene.render.hemicube;
    ctx->hemicube.offset = scene.render.offset_share * diagonal;
    // Far below the offset: only geometry closer than this along a face's axis is dropped.
    ctx->hemicube.near = 1e-6 * ctx->hemicube.offset + 1e-15 * diagonal;
    ctx->light_directed.hemicube = ctx->hemicube;
    ctx->light_directed.k = scene.render.emitter_resolution;
    ctx->light_directed.exact_outline = scene.render.exact_outline;
    if (vsp == VspKind::raster && scene.render.exact_outline &&
        (scene.render.light_directed || scene.render.integrator == IntegratorKind::automatic))
        ctx->shafts =
            std::make_unique<ShaftCache>(scene, ctx->raster, ctx->emitters, ctx->light_directed);
    for (const Material& m : scene.materials) {
        ReflectionFrustum none;
        none.k = 0;
        ctx->frusta.push_back(
            m.is_specular()
                ? make_reflection_frustum(m.frustum_angle, m.frustum_resolution, m.lobe_exponent)
                : none);
    }
    if (scene.render.integrator != IntegratorKind::hemicube)
        ctx->exact = std::make_unique<ExactDirectLight>(scene);
    if (radiosity) {
        RadiosityParams params;
        params.patch_size = radiosity_patch_size(scene);
        params.tolerance = scene.render.radiosity_tolerance;
        params.offsets = ctx->hemicube;
        params.rule = scene.render.form_factors;
        params.progress = hooks.progress;
        params.cancel = hooks.cancel;
        params.split = RowSplit{hooks.part, hooks.parts, hooks.share};
        // The patches' direct light as the render's: a hemi-cube of n = 32 resolves a small
        // emitter into a few pixels, and the light bounced from each patch would carry that
        // aliasing (docs/rendering.md, "Interreflection").
        tbb::enumerable_thread_specific<ThreadState> states;
        const RenderContext& c = *ctx;
        params.direct = [&c, &states](const Vec3& p, const Vec3& n) {
            return gather_direct_light(c, states.local(), p, n, 0.0);
        };
        // With the cache, the records' placement takes the last part of the pre-pass's
        // progress.
        const bool cache = scene.render.irradiance_cache;
        const double share = cache ? kRadiosityShare : 1.0;
        if (hooks.progress) params.progress = [&](double f) { hooks.progress(share * f); };
        if (hooks.restored) {
            restore_prepass(*ctx, *hooks.restored, params.patch_size);
        } else {
            ctx->radiosity = std::make_unique<Radiosity>(
                solve_radiosity(scene, *ctx->gather_vsp, ctx->emitters, params));
        }
        ctx->gather = ctx->hemicube;
        ctx->gather.n = scene.render.gather_hemicube;
        ctx->gather_dff =
            &shared_delta_form_factors(scene.render.gather_hemicube, scene.render.form_factors);
        ctx->gather_points = make_hemicube_points(scene.render.gather_hemicube);
        if (cache && !hooks.restored) {
            IrradianceCacheParams ic;
            ic.accuracy = scene.render.irradiance_accuracy;
            ic.min_spacing = scene.render.irradiance_min_spacing;
            ic.max_spacing = scene.render.irradiance_max_spacing;
            ic.hemicube = scene.render.irradiance_hemicube;
            ic.offsets = ctx->hemicube;
            ic.rule = scene.render.form_factors;
            if (hooks.progress)
                ic.progress = [&](double f) { hooks.progress(share + (1.0 - share) * f); };
            ic.cancel = hooks.cancel;
            ic.split = params.split;
            ctx->irradiance = std::make_unique<IrradianceCache>(place_irradiance_records(
                scene, ctx->camera, ctx->caster, *ctx->radiosity, *ctx->gather_vsp, ic));
        }
        if (hooks.save && !hooks.restored) hooks.save(pack_prepass(*ctx));
    }
    return ctx;
}

namespace {

// render.integrator = auto: per emitter, the exact term where few triangles can hide it (at
// most kAutoBudget, whose boxes meet its pyramid), the light-directed window elsewhere. At
// this budget the Cornell box is exact everywhere at the exact integrator's cost, and a
// crowded scene pays only the search for the budget's triangles (docs/benchmarks.md).
constexpr size_t kAutoBudget = 16;

// One light-directed hemi-cube, counted.
Rgb gather_windows(const RenderContext& ctx, ThreadState& ts, const Vec3& p, const Vec3& n,
                   double angle) {
    ++ts.stats.hemicubes;
    LightDirectedCounts counts;
    const Rgb sum = light_directed_gather(ctx.scene, *ctx.vsp, ctx.emitters, ctx.light_directed, p,
                                          n, angle, ts.light_directed, ts.hemicube.scratch,
                                          ts.stats.raster, counts, ctx.shafts.get(), &ts.shafts);
    ts.stats.windows += counts.windows;
    ts.stats.window_pixels += counts.window_pixels;
    ts.stats.windows_clear += counts.windows_clear;
    ts.stats.windows_outline_clear += counts.windows_outline_clear;
    ts.stats.windows_umbra += counts.windows_umbra;
    return sum;
}

Rgb gather_auto(const RenderContext& ctx, ThreadState& ts, const Vec3& p, const Vec3& n,
                double angle) {
    const Vec3 eye = p + ctx.hemicube.offset * n;
    const EmitterTable& emitters = ctx.emitters;
    std::vector<uint8_t>& skip = ts.light_directed.skip;
    skip.assign(emitters.count(), 1);
    Rgb sum(0.0);
    bool windows = false;
    for (uint32_t e = 0; e < emitters.count(); ++e) {
        uint32_t stored;
        double distance;
        if (!emitter_side_seen(ctx.scene, emitters, e, eye, stored, distance)) continue;
        const int polygon = static_cast<int>(emitters.polygon_of[e]);
        const double f = ctx.exact->visible_form_factor_within(polygon, eye, n, kAutoBudget);
        if (f >= 0.0) {
            ++ts.stats.exact_evaluations;
            sum += emitters.intensity[stored] * f;
        } else {
            skip[e] = 0;
            windows = true;
        }
    }
    if (windows) sum += gather_windows(ctx, ts, p, n, angle);
    skip.clear();
    return sum;
}

}  // namespace

Rgb gather_direct_light(const RenderContext& ctx, ThreadState& ts, const Vec3& p, const Vec3& n,
                        double angle) {
    if (ctx.settings.integrator == IntegratorKind::automatic)
        return gather_auto(ctx, ts, p, n, angle);
    if (ctx.exact) {
        // The exact term at the hemi-cube's own eye point, so both integrators see the same p.
        ++ts.stats.exact_evaluations;
        return ctx.exact->irradiance(p + ctx.hemicube.offset * n, n);
    }
    if (ctx.settings.light_directed) return gather_windows(ctx, ts, p, n, angle);
    ++ts.stats.hemicubes;
    return hemicube_gather(*ctx.vsp, ctx.emitters, *ctx.dff, ctx.hemicube, p, n, angle, ts.hemicube,
                           ts.stats.raster);
}

namespace {

// The light bounced off other surfaces: from the irradiance cache's records where they cover
// the point, else a full final gather.
Rgb indirect_light(const RenderContext& ctx, ThreadState& ts, const Vec3& p, const Vec3& n,
                   double angle) {
    Rgb value;
    if (ctx.irradiance && ctx.irradiance->interpolate(p, n, value)) {
        ++ts.stats.interpolated;
        return value;
    }
    ++ts.stats.gathers;
    return gather_reflected_radiosity(*ctx.radiosity, *ctx.gather_vsp, *ctx.gather_dff,
                                      ctx.gather_points, ctx.gather, p, n, angle, ts.hemicube,
                                      ts.gather_maps, ts.stats.raster);
}

// Eq. (5): the weighted sum over the reflection frustum's pixels, each a ray shaded in turn.
Rgb reflect(const RenderContext& ctx, ThreadState& ts, const SurfaceHit& hit, const Vec3& n,
            const Vec3& ray_dir, int depth, uint64_t key, const ReflectionFrustum& frustum) {
    const Vec3 r = mirror_direction(glm::normalize(ray_dir), n);
    // Orientation jitter turns the frustum about the mirror direction, as it turns hemi-cubes:
    // the pattern of a low-resolution frustum becomes noise.
    const double turn =
        ctx.settings.orientation_jitter
            ? 2.0 * kPi * random01(ctx.settings.seed, key, depth, kDimFrustumOrientation)
            : 0.0;
    const Frame frame = rotate_about_normal(make_frame(r), turn);
    const Vec3 origin = hit.position + ctx.hemicube.offset * n;
    const MultiView view = make_frustum_view(origin, frame, std::max(frustum.angle, 1e-4),
                                             frustum.k, ctx.hemicube.near);
    ctx.vsp->render(view, ts.frustum, ts.hemicube.scratch, ts.stats.raster);
    ++ts.stats.frusta;
    // Copy the IDs out: shading the pixels may render nested frusta into the same target.
    const int k = frustum.k;
    const size_t base = ts.frustum_ids.size();
    for (int j = 0; j < k; ++j) {
        for (int i = 0; i < k; ++i)
            ts.frustum_ids.push_back(ts.frustum[0].id_at(i, j));
    }
    Rgb sum(0.0);
    for (int q = 0; q < k * k; ++q) {
        const uint32_t stored = ts.frustum_ids[base + q];
        if (stored == kNoId || frustum.weight[q] == 0.0) continue;
        const Vec3 dir = frame.to_world(frustum.direction[q]);
        if (glm::dot(dir, n) <= 0.0) continue;  // below the surface: blocked
        SurfaceHit h;
        if (!intersect_surface(ctx.scene, ctx.emitters.polygon(stored), Ray{origin, dir}, &h) ||
            !(h.t > 0.0)) {
            continue;
        }
        sum += frustum.weight[q] * shade(ctx, ts, h, dir, depth + 1, hash_combine(key, q + 1));
    }
    ts.frustum_ids.resize(base);
    return sum;
}

}  // namespace

Rgb shade(const RenderContext& ctx, ThreadState& ts, const SurfaceHit& hit, const Vec3& ray_dir,
          int depth, uint64_t key) {
    const Polygon& poly = ctx.scene.polygons[hit.polygon];
    const Material& m = ctx.scene.materials[poly.material];
    Rgb radiance(0.0);
    if (m.is_emitter() && (glm::dot(poly.normal, ray_dir) < 0.0 || m.two_sided))
        radiance += m.emission;
    // Shade the side the ray sees.
    const Vec3 n = glm::dot(hit.normal, ray_dir) > 0.0 ? -hit.normal : hit.normal;
    if (m.diffuse != Rgb(0.0)) {
        const double angle =
            ctx.settings.orientation_jitter
                ? 2.0 * kPi * random01(ctx.settings.seed, key, depth, kDimOrientation)
                : 0.0;
        Rgb arriving = gather_direct_light(ctx, ts, hit.position, n, angle);
        if (ctx.radiosity) arriving += indirect_light(ctx, ts, hit.position, n, angle);
        radiance += m.diffuse * arriving;
    }
    const ReflectionFrustum& frustum = ctx.frusta[poly.material];
    if (frustum.k > 0 && depth < ctx.settings.reflection_depth) {
        radiance += m.specular * reflect(ctx, ts, hit, n, ray_dir, depth, key, frustum);
    }
    return radiance;
}

}  // namespace hcrt
