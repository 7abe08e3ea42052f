// A fixed rasterizer workload for instruction counting and profiling, e.g.
//   valgrind --tool=callgrind bench/raster_probe room 1000 32 200
// renders 200 hemi-cubes (n = 32) in the 1k-triangle room and prints the stage counters.
// Instruction counts do not drift with the machine's clock the way timings do.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench/workloads.h"
#include "raster/rasterizer.h"
#include "raster/simd.h"

using namespace hcrt;

int main(int argc, char** argv) {
    if (argc != 5 || (std::string(argv[1]) != "room" && std::string(argv[1]) != "soup")) {
        std::fprintf(stderr, "usage: raster_probe room|soup TRIANGLES N COUNT\n");
        return 2;
    }
    const std::string kind = argv[1];
    const int triangles = std::atoi(argv[2]), n = std::atoi(argv[3]), count = std::atoi(argv[4]);
    const TriangleSoup soup = bench_soup(kind, triangles);
    const RasterScene scene = make_raster_scene(soup.positions, soup.triangles, soup.ids);
    const std::vector<MultiView> views = random_placements(count, n, 1);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    uint64_t checksum = 14695981039346656037ull;
    // The best of five passes: the least disturbed by the machine (one under valgrind, where
    // HCRT_PROBE_PASSES=1 keeps instruction counts to one pass).
    const char* passes_env = std::getenv("HCRT_PROBE_PASSES");
    const int passes = passes_env ? std::max(1, std::atoi(passes_env)) : 5;
    double best = 1e300;
    for (int pass = 0; pass < passes; ++pass) {
        const auto start = std::chrono::steady_clock::now();
        for (const MultiView& view : views) {
            rasterize(scene, view, targets, scratch, stats);
            if (pass == 0)  // every ID and depth bit of every face, so any change shows
                for (const RasterTarget& t : targets) {
                    for (size_t i = 0; i < t.id.size(); ++i) {
                        uint32_t depth_bits;
                        std::memcpy(&depth_bits, &t.depth[i], sizeof depth_bits);
                        checksum = (checksum ^ t.id[i]) * 1099511628211ull;
                        checksum = (checksum ^ depth_bits) * 1099511628211ull;
                    }
                }
        }
        best = std::min(best, std::chrono::duration<double, std::micro>(
                                  std::chrono::steady_clock::now() - start)
                                  .count());
    }
    std::printf("%.2f us per hemi-cube (best of %d)\n", best / count, passes);
    const double v = double(stats.views);
    std::printf(
        "hemicubes %d  submitted %.0f  set up %.0f  tiles %.0f  pixels %.0f  clipped %.1f  "
        "checksum %llu (%s)\n",
        count, stats.triangles_submitted / v, stats.triangles_setup / v, stats.tiles_touched / v,
        stats.pixels_written / v, stats.triangles_clipped / v,
        static_cast<unsigned long long>(checksum), simd::instruction_set());
    std::printf(
        "nodes %.0f  clusters %.0f (inside %.0f, packed in %.0f faces)  transformed %.0f  "
        "projected %.0f  triangle-faces %.0f  outcode-culled %.0f  empty %.0f\n",
        stats.nodes_visited / v, stats.clusters_drawn / v, stats.clusters_inside / v,
        stats.cluster_faces_packed / v, stats.vertices_transformed / v,
        stats.vertices_projected / v, stats.triangle_faces / v, stats.triangles_culled / v,
        stats.triangles_empty / v);
    int small = 0;
    for (const RasterCluster& c : scene.clusters)
        small += c.vertex_count <= 64;
    std::printf("clusters in scene %zu, with at most 64 vertices %d\n", scene.clusters.size(),
                small);
    return 0;
}
