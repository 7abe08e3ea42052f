// The integrator end to end: the Cornell box at 512 x 512, n = 32, x-y and orientation jitter,
// adaptive supersampling to depth 2 (scenes/cornell-box.json), with the paper's full hemi-cube
// (render.light_directed = false: its rate is what the rasterizer's compares with), at 1 and 2
// threads; and the
// rasterizer alone on hemi-cubes placed where that render places them; and radiosity's final
// gather, whole and rasterized alone. Ends with the ratios issue 4 asks for (the integrator's
// hemi-cube rate over the rasterizer's, its own overhead, and the speed-up from 1 to 2
// threads) and the gather's rate over its rasterization's.

#include <benchmark/benchmark.h>

#include "core/random.h"
#include "core/scene/scene_loader.h"
#include "ratio_reporter.h"
#include "render/integrator.h"
#include "render/item_buffer_box.h"
#include "render/shading.h"

using namespace hcrt;

namespace {

const Scene& cornell() {
    static const Scene scene = [] {
        Scene s = load_scene(std::string(HCRT_SOURCE_DIR) + "/scenes/cornell-box.json");
        s.render.light_directed = false;
        return s;
    }();
    return scene;
}

void BM_CornellRender(benchmark::State& state) {
    RenderOptions options;
    options.threads = static_cast<int>(state.range(0));
    RenderStats stats;
    for (auto _ : state) {
        const RenderResult r = render_image(cornell(), options);
        stats = r.stats;
        benchmark::DoNotOptimize(r.image.pixels.data());
    }
    state.counters["hemicubes"] = double(stats.hemicubes);
    state.counters["hc/s"] = double(stats.hemicubes) / stats.wall_seconds;
    state.counters["wall_s"] = stats.wall_seconds;
    state.counters["spp"] = double(stats.samples) / double(stats.pixels);
}

// Hemi-cubes as the render makes them: at the surface points primary rays through random image
// positions hit, turned by random angles.
void BM_CornellHemicubesOnly(benchmark::State& state) {
    const Scene& scene = cornell();
    auto ctx = make_render_context(scene, VspKind::raster);
    std::vector<MultiView> views;
    Rng rng(5);
    while (views.size() < 4096) {
        const Ray ray = ctx->camera.ray(rng.uniform(0, scene.camera.width),
                                        rng.uniform(0, scene.camera.height));
        const auto hit = ctx->caster.closest_hit(ray, 0, kInfinity);
        if (!hit) continue;
        SurfaceHit s;
        if (!intersect_surface(scene, static_cast<int>(hit->polygon), ray, &s)) continue;
        const Vec3 n = glm::dot(s.normal, ray.dir) > 0 ? -s.normal : s.normal;
        const Frame f = rotate_about_normal(make_frame(n), rng.uniform(0, 2 * kPi));
        views.push_back(make_hemicube_view(s.position + ctx->hemicube.offset * n, f,
                                           ctx->hemicube.n, ctx->hemicube.near));
    }
    HemicubeState hs;
    RasterStats stats;
    size_t i = 0;
    for (auto _ : state) {
        ctx->vsp->render(views[i++ % views.size()], hs.faces, hs.scratch, stats);
        benchmark::DoNotOptimize(hs.faces[0].id.data());
    }
    state.counters["hc/s"] =
        benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
    const double v = double(stats.views);
    state.counters["setup/hc"] = double(stats.triangles_setup) / v;
    state.counters["clipped/hc"] = double(stats.triangles_clipped) / v;
    state.counters["tiles/hc"] = double(stats.tiles_touched) / v;
}

// The final gather of render.indirect = radiosity as the render makes it (n = 12, at the
// same kind of points), whole, and its rasterization alone: what the lookup of the seen
// points' radiosity adds to the hemi-cube it reads.
struct GatherBench {
    std::unique_ptr<RenderContext> ctx;
    std::vector<std::pair<Vec3, Vec3>> points;  // position, normal
    std::vector<double> angles;
};

const GatherBench& gather_bench() {
    static const Scene scene = [] {
        Scene s = cornell();
        s.render.light_directed = true;
        s.render.indirect = IndirectKind::radiosity;
        return s;
    }();
    static const GatherBench b = [] {
        GatherBench g;
        g.ctx = make_render_context(scene, VspKind::raster);
        Rng rng(7);
        while (g.points.size() < 4096) {
            const Ray ray = g.ctx->camera.ray(rng.uniform(0, scene.camera.width),
                                              rng.uniform(0, scene.camera.height));
            const auto hit = g.ctx->caster.closest_hit(ray, 0, kInfinity);
            if (!hit) continue;
            SurfaceHit s;
            if (!intersect_surface(scene, static_cast<int>(hit->polygon), ray, &s)) continue;
            const Vec3 n = glm::dot(s.normal, ray.dir) > 0 ? -s.normal : s.normal;
            g.points.emplace_back(s.position, n);
            g.angles.push_back(rng.uniform(0, 2 * kPi));
        }
        return g;
    }();
    return b;
}

void BM_CornellGather(benchmark::State& state) {
    const GatherBench& g = gather_bench();
    const RenderContext& c = *g.ctx;
    HemicubeState hs;
    GatherMaps maps;
    RasterStats stats;
    size_t i = 0;
    for (auto _ : state) {
        const size_t k = i++ % g.points.size();
        const Rgb sum = gather_reflected_radiosity(
            *c.radiosity, *c.gather_vsp, *c.gather_dff, c.gather_points, c.gather,
            g.points[k].first, g.points[k].second, g.angles[k], hs, maps, stats);
        benchmark::DoNotOptimize(sum);
    }
    state.counters["gathers/s"] =
        benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_CornellGatherRasterOnly(benchmark::State& state) {
    const GatherBench& g = gather_bench();
    const RenderContext& c = *g.ctx;
    HemicubeState hs;
    RasterStats stats;
    size_t i = 0;
    for (auto _ : state) {
        const size_t k = i++ % g.points.size();
        const auto& [p, n] = g.points[k];
        const Frame frame = rotate_about_normal(make_frame(n), g.angles[k]);
        c.gather_vsp->render(
            make_hemicube_view(p + c.gather.offset * n, frame, c.gather.n, c.gather.near), hs.faces,
            hs.scratch, stats);
        benchmark::DoNotOptimize(hs.faces[0].id.data());
    }
    state.counters["gathers/s"] =
        benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_CornellGather)->Name("cornell/gather")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CornellGatherRasterOnly)
    ->Name("cornell/gather-raster-only")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CornellHemicubesOnly)->Name("cornell/hemicubes-only")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CornellRender)
    ->Name("cornell/render/threads")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    hcrt::bench::RatioReporter reporter({
        {"integrator hemi-cubes/s over the rasterizer alone (1 thread)",
         "cornell/render/threads/1/iterations:1/real_time", "cornell/hemicubes-only", "hc/s"},
        {"render speed-up from 1 to 2 threads", "cornell/render/threads/1/iterations:1/real_time",
         "cornell/render/threads/2/iterations:1/real_time", ""},
        {"radiosity gathers/s over their rasterization alone", "cornell/gather",
         "cornell/gather-raster-only", "gathers/s"},
    });
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
