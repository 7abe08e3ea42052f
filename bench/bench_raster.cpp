// Rasterizer benchmarks: hemi-cubes in closed tessellated rooms and random soups (tile
// rasterizer against Embree on the same placements), and raw throughput by triangle size.

#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <memory>

#include "bench/workloads.h"
#include "raster/simd.h"
#include "raster/visible_surface_processor.h"

using namespace hcrt;

namespace {

struct BenchScene {
    TriangleSoup soup;
    RasterScene raster;
    std::unique_ptr<VisibleSurfaceProcessor> embree;
    std::vector<MultiView> views32, views64, views128;
};

BenchScene& scene(const std::string& kind, int64_t triangles) {
    static std::map<std::string, std::unique_ptr<BenchScene>> cache;
    const std::string key = kind + std::to_string(triangles);
    auto& slot = cache[key];
    if (!slot) {
        slot = std::make_unique<BenchScene>();
        slot->soup = bench_soup(kind, triangles);
        slot->raster =
            make_raster_scene(slot->soup.positions, slot->soup.triangles, slot->soup.ids);
        slot->embree = make_embree_vsp(slot->raster);
        slot->views32 = random_placements(256, 32, 1);
        slot->views64 = random_placements(256, 64, 1);
        slot->views128 = random_placements(256, 128, 1);
    }
    return *slot;
}

void hemicube(benchmark::State& state, const std::string& kind, bool use_embree, int64_t triangles,
              int n) {
    BenchScene& s = scene(kind, triangles);
    const auto& views = n == 32 ? s.views32 : (n == 64 ? s.views64 : s.views128);
    const TileRasterizerVsp raster(s.raster);
    const VisibleSurfaceProcessor& vsp =
        use_embree ? *s.embree : static_cast<const VisibleSurfaceProcessor&>(raster);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    size_t i = 0;
    for (auto _ : state) {
        vsp.render(views[i++ % views.size()], targets, scratch, stats);
        benchmark::DoNotOptimize(targets[0].id.data());
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["tris"] = double(s.raster.triangle_count());
    if (!use_embree) {
        const double v = double(stats.views);
        state.counters["submitted/hc"] = double(stats.triangles_submitted) / v;
        state.counters["setup/hc"] = double(stats.triangles_setup) / v;
        state.counters["tiles/hc"] = double(stats.tiles_touched) / v;
        state.counters["clipped/hc"] = double(stats.triangles_clipped) / v;
        state.counters["nodes/hc"] = double(stats.nodes_visited) / v;
        state.counters["clusters/hc"] = double(stats.clusters_drawn) / v;
    }
    state.SetLabel(use_embree ? "embree rtcIntersect16" : simd::instruction_set());
}

// The tile rasterizer and Embree on the same placements in alternating blocks of 32 within
// each iteration, each block timed on its own (which goes first alternates too). Both see the
// machine within milliseconds of each other, so their ratio ("speed-up", the Embree time over
// the rasterizer's) does not follow the clock's drift, which can slow every repetition of one
// separate benchmark and none of its partner's.
void hemicube_paired(benchmark::State& state, const std::string& kind, int64_t triangles, int n) {
    BenchScene& s = scene(kind, triangles);
    const auto& views = n == 32 ? s.views32 : (n == 64 ? s.views64 : s.views128);
    const TileRasterizerVsp raster(s.raster);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    constexpr size_t kBlock = 32;
    size_t next = 0;
    auto block = [&](const VisibleSurfaceProcessor& vsp) {
        const auto start = std::chrono::steady_clock::now();
        for (size_t k = 0; k < kBlock; ++k) {
            vsp.render(views[(next + k) % views.size()], targets, scratch, stats);
            benchmark::DoNotOptimize(targets[0].id.data());
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    double raster_s = 0, embree_s = 0;
    uint64_t blocks = 0;
    for (auto _ : state) {
        if (blocks % 2 == 0) {
            raster_s += block(raster);
            embree_s += block(*s.embree);
        } else {
            embree_s += block(*s.embree);
            raster_s += block(raster);
        }
        next += kBlock;
        ++blocks;
    }
    const double hemicubes = double(blocks * kBlock);
    state.counters["raster_us"] = raster_s / hemicubes * 1e6;
    state.counters["embree_us"] = embree_s / hemicubes * 1e6;
    state.counters["speed-up"] = embree_s / raster_s;
    state.counters["tris"] = double(s.raster.triangle_count());
}

}  // namespace

// Registered in pairs, the tile rasterizer and Embree on the same placements one after the
// other, so that each ratio compares timings taken at nearly the same moment.
static const bool kRegistered = [] {
    for (const char* kind : {"room", "soup"}) {
        for (int64_t t : {1000, 10000, 100000}) {
            for (int64_t n : {32, 64, 128}) {
                for (bool embree : {false, true}) {
                    const std::string name =
                        std::string("hemicube/") + kind + (embree ? "/embree" : "/raster") +
                        "/tris:" + std::to_string(t) + "/n:" + std::to_string(n);
                    const std::string k = kind;
                    benchmark::RegisterBenchmark(name.c_str(), [k, embree, t,
                                                                n](benchmark::State& st) {
                        hemicube(st, k, embree, t, static_cast<int>(n));
                    })->Unit(benchmark::kMicrosecond);
                }
            }
        }
    }
    for (const char* kind : {"room", "soup"}) {
        for (int64_t t : {1000, 10000, 100000}) {
            const std::string name =
                std::string("hemicube_paired/") + kind + "/tris:" + std::to_string(t) + "/n:32";
            const std::string k = kind;
            benchmark::RegisterBenchmark(name.c_str(), [k, t](benchmark::State& st) {
                hemicube_paired(st, k, t, 32);
            })->Unit(benchmark::kMillisecond);
        }
    }
    return true;
}();

namespace {

// Raw throughput: N random triangles of about `area` pixels each, at depths 1 to 2, into one
// 512 x 512 face; every triangle overlaps the face.
struct ThroughputScene {
    RasterScene raster;
    MultiView view;
    size_t triangles = 0;
};

const ThroughputScene& throughput_scene(int area) {
    static std::map<int, std::unique_ptr<ThroughputScene>> cache;
    auto& slot = cache[area];
    if (!slot) {
        slot = std::make_unique<ThroughputScene>();
        const int count = area <= 1 ? 200000 : (area <= 10 ? 60000 : (area <= 100 ? 12000 : 2000));
        TriangleSoup soup;
        Rng rng(area);
        // A 90-degree frustum of 512 pixels: 256 pixels per unit at depth 1.
        for (int t = 0; t < count; ++t) {
            const double z = rng.uniform(1.0, 2.0);
            const Vec3 c(rng.uniform(-0.95, 0.95) * z, rng.uniform(-0.95, 0.95) * z, z);
            const double side = z / 256.0 * std::sqrt(4.0 * area / std::sqrt(3.0));
            const double a = rng.uniform(0, 6.28318);
            Vec3 v[3];
            for (int k = 0; k < 3; ++k) {
                const double b = a + k * 2.0943951;
                v[k] = c + side / std::sqrt(3.0) * Vec3(std::cos(b), std::sin(b), 0.0);
            }
            soup.add_triangle(v[0], v[1], v[2], static_cast<uint32_t>(t));
        }
        slot->raster = make_raster_scene(soup.positions, soup.triangles, soup.ids);
        slot->view = make_frustum_view(Vec3(0.0), Frame{}, 1.5707963267948966, 512, 1e-6);
        slot->triangles = static_cast<size_t>(count);
    }
    return *slot;
}

void BM_Throughput(benchmark::State& state) {
    const ThroughputScene& s = throughput_scene(static_cast<int>(state.range(0)));
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget target[1];
    for (auto _ : state) {
        rasterize(s.raster, s.view, target, scratch, stats);
        benchmark::DoNotOptimize(target[0].id.data());
    }
    state.counters["Mtris/s"] = benchmark::Counter(double(s.triangles) * state.iterations() / 1e6,
                                                   benchmark::Counter::kIsRate);
    state.counters["Gpix/s"] =
        benchmark::Counter(double(stats.pixels_written) / 1e9, benchmark::Counter::kIsRate);
    state.counters["px/tri"] =
        double(stats.pixels_written) / (double(s.triangles) * state.iterations());
    state.SetLabel(simd::instruction_set());
}

}  // namespace

BENCHMARK(BM_Throughput)
    ->Arg(1)
    ->Arg(10)
    ->Arg(100)
    ->Arg(1000)
    ->ArgName("px")
    ->Unit(benchmark::kMicrosecond)
    ->Name("throughput/512x512");
