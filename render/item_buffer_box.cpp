#include "render/item_buffer_box.h"

#include <algorithm>

namespace hcrt {

ItemBufferBox make_item_buffer_box(const RenderContext& ctx, double x0, double y0, double step,
                                   int width, int height, RasterTarget& target, ThreadState& ts) {
    const MultiView view =
        make_camera_view(ctx.camera, x0, y0, step, width, height, ctx.hemicube.near);
    std::span<RasterTarget> targets(&target, 1);
    ctx.vsp->render(view, targets, ts.hemicube.scratch, ts.stats.raster);
    return ItemBufferBox{x0, y0, step, width, height, &target};
}

namespace {

// The nearest hit of the ray on one polygon's triangles, or infinity.
double polygon_hit(const RenderContext& ctx, int polygon, const Ray& ray) {
    const Polygon& p = ctx.scene.polygons[polygon];
    double best = kInfinity;
    for (int t = p.first_triangle; t < p.first_triangle + p.triangle_count; ++t) {
        const auto hit = ctx.caster.intersect_triangle(static_cast<uint32_t>(t), ray);
        if (hit && *hit > 0.0 && *hit < best) best = *hit;
    }
    return best;
}

std::optional<SurfaceHit> exact_surface(const RenderContext& ctx, int polygon, const Ray& ray) {
    SurfaceHit hit;
    if (!intersect_surface(ctx.scene, polygon, ray, &hit)) return std::nullopt;
    return hit;
}

}  // namespace

std::optional<SurfaceHit> primary_hit(const RenderContext& ctx, const ItemBufferBox& box, double x,
                                      double y, int i, int j, RenderStats& stats) {
    const Ray ray = ctx.camera.ray(x, y);
    if (i >= 0) {
        ++stats.primary_item_buffer;
        const uint32_t stored = box.target->id_at(i, j);
        if (stored == kNoId) return std::nullopt;
        if (auto hit = exact_surface(ctx, ctx.emitters.polygon(stored), ray)) return hit;
    } else {
        // The four lattice neighbours' polygons.
        const double u = (x - box.x0) / box.step, v = (y - box.y0) / box.step;
        const int iu = static_cast<int>(std::floor(u)), iv = static_cast<int>(std::floor(v));
        int candidates[4];
        int count = 0;
        for (int dj = 0; dj <= 1; ++dj) {
            for (int di = 0; di <= 1; ++di) {
                const int ci = std::clamp(iu + di, 0, box.width - 1);
                const int cj = std::clamp(iv + dj, 0, box.height - 1);
                const uint32_t stored = box.target->id_at(ci, cj);
                if (stored == kNoId) continue;
                const int p = ctx.emitters.polygon(stored);
                if (std::find(candidates, candidates + count, p) == candidates + count)
                    candidates[count++] = p;
            }
        }
        double best_t = kInfinity;
        int best = -1;
        for (int k = 0; k < count; ++k) {
            const double t = polygon_hit(ctx, candidates[k], ray);
            if (t < best_t || (t == best_t && candidates[k] < best)) {
                best_t = t;
                best = candidates[k];
            }
        }
        if (best >= 0 && !ctx.caster.any_hit(ray, 0.0, best_t)) {
            ++stats.primary_candidates;
            if (auto hit = exact_surface(ctx, best, ray)) return hit;
        }
    }
    ++stats.primary_ray_cast;
    const auto hit = ctx.caster.closest_hit(ray, 0.0, kInfinity);
    if (!hit) return std::nullopt;
    return exact_surface(ctx, static_cast<int>(hit->polygon), ray);
}

}  // namespace hcrt
