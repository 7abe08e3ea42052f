// Light-directed hemi-cubes against the full hemi-cube and the exact integrator, in one run.
//
// Accuracy: six floor scenes of the plate-2 kind (bench/accuracy_scenes.h), direct light only,
// evaluated at the centres of a 64 x 64 grid of floor points with orientation jitter (a random
// turn per point, fixed seed) and no other anti-aliasing. Each benchmark reports its RMSE
// against the exact integrator as a share of the mean lit value, the pixels it rasterizes and
// the triangles it submits per point, and its time per point.
//
// Cost: per shaded point in scenes/room.json and scenes/cornell-box.json, at the surface points
// that primary rays through random image positions hit, for the full hemi-cube (n = 32), the
// light-directed hemi-cube and the exact integrator.

#include <benchmark/benchmark.h>

#include <map>

#include "accuracy_scenes.h"
#include "core/random.h"
#include "core/scene/scene_loader.h"
#include "ratio_reporter.h"
#include "render/direct/exact_direct_light.h"
#include "render/shading.h"

using namespace hcrt;

namespace {

struct Point {
    Vec3 p, n;
    double angle;
};

struct Workload {
    Scene scene;
    std::vector<Point> points;
    std::vector<double> reference;  // exact, per point (sum of channels)
    double mean_lit = 0.0;
};

std::vector<Point> floor_points(const bench::AccuracyScene& a) {
    std::vector<Point> pts;
    Rng rng(17);
    const int g = 64;
    for (int j = 0; j < g; ++j) {
        for (int i = 0; i < g; ++i) {
            const double x = a.x0 + (a.x1 - a.x0) * (i + 0.5) / g;
            const double z = a.z0 + (a.z1 - a.z0) * (j + 0.5) / g;
            pts.push_back({Vec3(x, 0, z), Vec3(0, 1, 0), rng.uniform(0, 2 * kPi)});
        }
    }
    return pts;
}

std::vector<Point> camera_points(const Scene& scene, size_t count) {
    const CameraFrame camera = make_camera_frame(scene.camera);
    RayCaster caster(scene);
    std::vector<Point> pts;
    Rng rng(5);
    while (pts.size() < count) {
        const Ray ray =
            camera.ray(rng.uniform(0, scene.camera.width), rng.uniform(0, scene.camera.height));
        const auto hit = caster.closest_hit(ray, 0, kInfinity);
        if (!hit) continue;
        SurfaceHit s;
        if (!intersect_surface(scene, static_cast<int>(hit->polygon), ray, &s)) continue;
        const Vec3 n = glm::dot(s.normal, ray.dir) > 0 ? -s.normal : s.normal;
        pts.push_back({s.position, n, rng.uniform(0, 2 * kPi)});
    }
    return pts;
}

void set_reference(Workload& w) {
    const ExactDirectLight exact(w.scene);
    const double offset = w.scene.render.offset_share * w.scene.bounds.diagonal();
    double lit = 0.0;
    int lit_count = 0;
    for (const Point& pt : w.points) {
        const Rgb e = exact.irradiance(pt.p + offset * pt.n, pt.n);
        w.reference.push_back(e.r + e.g + e.b);
        if (w.reference.back() > 0.0) {
            lit += w.reference.back();
            ++lit_count;
        }
    }
    w.mean_lit = lit / std::max(lit_count, 1);
}

Workload& accuracy_workload(int index) {
    static std::map<int, Workload> cache;
    auto it = cache.find(index);
    if (it != cache.end()) return it->second;
    const bench::AccuracyScene a = bench::accuracy_scene(index);
    Workload w;
    w.scene = load_scene_from_text(a.json, a.name + ".json", ".");
    w.points = floor_points(a);
    set_reference(w);
    return cache.emplace(index, std::move(w)).first->second;
}

Workload& shipped_workload(const std::string& name) {
    static std::map<std::string, Workload> cache;
    auto it = cache.find(name);
    if (it != cache.end()) return it->second;
    Workload w;
    w.scene = load_scene(std::string(HCRT_SOURCE_DIR) + "/scenes/" + name);
    w.points = camera_points(w.scene, 4096);
    set_reference(w);
    return cache.emplace(name, std::move(w)).first->second;
}

// How direct light is gathered: 0 full hemi-cube (n), 1 light-directed (n, K), 2 exact, 3 auto.
void run(benchmark::State& state, Workload& w, int mode, int n, int k) {
    Scene scene = w.scene;
    scene.render.hemicube = n;
    scene.render.light_directed = mode == 1;
    scene.render.emitter_resolution = k;
    scene.render.integrator = mode == 2   ? IntegratorKind::exact
                              : mode == 3 ? IntegratorKind::automatic
                                          : IntegratorKind::hemicube;
    auto ctx = make_render_context(scene, VspKind::raster);
    ThreadState ts;
    std::vector<double> values(w.points.size());
    for (auto _ : state) {
        ts.stats = RenderStats{};
        for (size_t i = 0; i < w.points.size(); ++i) {
            const Point& pt = w.points[i];
            const Rgb e = gather_direct_light(*ctx, ts, pt.p, pt.n, pt.angle);
            values[i] = e.r + e.g + e.b;
        }
        benchmark::DoNotOptimize(values.data());
    }
    double se = 0.0;
    for (size_t i = 0; i < values.size(); ++i)
        se += (values[i] - w.reference[i]) * (values[i] - w.reference[i]);
    const double points = double(w.points.size());
    state.counters["rmse%"] = 100.0 * std::sqrt(se / points) / w.mean_lit;
    state.counters["us/pt"] = benchmark::Counter(
        points * double(state.iterations()),
        benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
    const RenderStats& s = ts.stats;
    state.counters["px/pt"] = mode == 1   ? double(s.window_pixels) / points
                              : mode == 0 ? 3.0 * n * n
                                          : 0.0;
    state.counters["tris/pt"] = double(s.raster.triangles_submitted) / points;
    state.counters["win/pt"] = double(s.windows) / points;
    state.counters["clip/pt"] = double(s.raster.triangles_clipped) / points;
    state.counters["setup/pt"] = double(s.raster.triangles_setup) / points;
}

constexpr int kDefaultK = 16;

void register_all() {
    for (int i = 0; i < bench::kAccuracyScenes; ++i) {
        const std::string name = "accuracy/" + bench::accuracy_scene(i).name;
        benchmark::RegisterBenchmark((name + "/full32").c_str(), [i](benchmark::State& s) {
            run(s, accuracy_workload(i), 0, 32, 0);
        })->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark((name + "/full128").c_str(), [i](benchmark::State& s) {
            run(s, accuracy_workload(i), 0, 128, 0);
        })->Unit(benchmark::kMillisecond);
        for (int k : {8, 16, 32}) {
            benchmark::RegisterBenchmark(
                (name + "/directed" + std::to_string(k)).c_str(),
                [i, k](benchmark::State& s) { run(s, accuracy_workload(i), 1, 32, k); })
                ->Unit(benchmark::kMillisecond);
        }
        benchmark::RegisterBenchmark((name + "/exact").c_str(), [i](benchmark::State& s) {
            run(s, accuracy_workload(i), 2, 32, 0);
        })->Unit(benchmark::kMillisecond);
    }
    for (const std::string scene : {"room.json", "cornell-box.json", "sierpinski-room.json"}) {
        const std::string name = "cost/" + scene.substr(0, scene.size() - 5);
        benchmark::RegisterBenchmark((name + "/full32").c_str(), [scene](benchmark::State& s) {
            run(s, shipped_workload(scene), 0, 32, 0);
        })->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark((name + "/directed").c_str(), [scene](benchmark::State& s) {
            run(s, shipped_workload(scene), 1, 32, kDefaultK);
        })->Unit(benchmark::kMillisecond);
        for (int k : {4, 8}) {
            benchmark::RegisterBenchmark(
                (name + "/directed" + std::to_string(k)).c_str(),
                [scene, k](benchmark::State& s) { run(s, shipped_workload(scene), 1, 32, k); })
                ->Unit(benchmark::kMillisecond);
        }
        benchmark::RegisterBenchmark((name + "/exact").c_str(), [scene](benchmark::State& s) {
            run(s, shipped_workload(scene), 2, 32, 0);
        })->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark((name + "/auto").c_str(), [scene](benchmark::State& s) {
            run(s, shipped_workload(scene), 3, 32, kDefaultK);
        })->Unit(benchmark::kMillisecond);
    }
}

}  // namespace

int main(int argc, char** argv) {
    register_all();
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    std::vector<hcrt::bench::RatioSpec> specs;
    for (int i = 0; i < bench::kAccuracyScenes; ++i) {
        const std::string name = "accuracy/" + bench::accuracy_scene(i).name;
        specs.push_back({name + ": directed K=16 time over full n=32", name + "/directed16",
                         name + "/full32", ""});
    }
    for (const std::string scene : {"room", "cornell-box", "sierpinski-room"}) {
        const std::string name = "cost/" + scene;
        specs.push_back(
            {name + ": directed time over full n=32", name + "/directed", name + "/full32", ""});
        specs.push_back(
            {name + ": directed time over exact", name + "/directed", name + "/exact", ""});
    }
    hcrt::bench::RatioReporter reporter(specs);
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
