// What one item-buffer box costs to render, against what it costs the process that writes the
// image (rank 0 of an MPI job, or the one process) to take it in and write it: the numbers
// behind the scale model of docs/benchmarks.md ("Scale").
//
// - room/render: scenes/room.json at 512 x 384 on one thread, timed per 64 x 64 box.
// - write/exr-aov-tile, write/exr-rgb-tile: one 64 x 64 tile, into a tiled EXR (zip) with every
//   AOV (15 channels) or RGB alone.
// - write/png-band: one 64-row band of a 2048-wide PNG; per box it is a 32nd of that.
// - queue/elsewhere: a box's pixels from another rank put in their band (BoxQueue).

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <optional>

#include "core/image/image.h"
#include "core/scene/scene_loader.h"
#include "ratio_reporter.h"
#include "render/integrator.h"
#include "render/output/box_queue.h"

using namespace hcrt;

namespace {

constexpr int kBox = 64;

std::filesystem::path temp_file(const char* name) {
    return std::filesystem::temp_directory_path() /
           ("hcrt_bench_stream_" + std::to_string(::getpid()) + "_" + name);
}

// A tile of `channels` channels with values that compress as rendered images do (smooth).
Image tile(const std::vector<std::string>& channels, int x, int y, int w, int h) {
    Image t = make_image(w, h, channels);
    t.x = x;
    t.y = y;
    for (int j = 0; j < h; ++j) {
        for (int i = 0; i < w; ++i) {
            float* p = t.at(i, j);
            for (int c = 0; c < t.channel_count(); ++c)
                p[c] =
                    c == 4 || c == 5 ? float(1 + (x + i) / 17) : 0.001f * float(x + i + y + j + c);
        }
    }
    return t;
}

void BM_RoomRender(benchmark::State& state) {
    static const Scene scene = load_scene(std::string(HCRT_SOURCE_DIR) + "/scenes/room.json");
    RenderOptions options;
    options.threads = 1;
    for (auto _ : state) {
        const RenderResult r = render_image(scene, options);
        benchmark::DoNotOptimize(r.image.pixels.data());
        // The time of one box: what the ratios below compare.
        state.SetIterationTime(r.stats.wall_seconds / double(r.stats.boxes));
        state.counters["boxes"] = double(r.stats.boxes);
    }
}

// Tiles written in order into a 2048 x 2048 tiled EXR, opened again when it is full.
void write_tiles(benchmark::State& state, bool aovs) {
    const std::vector<std::string> channels = image_channels(aovs);
    Image layout;
    layout.width = layout.height = 2048;
    layout.channels = channels;
    const std::filesystem::path path = temp_file(aovs ? "aov.exr" : "rgb.exr");
    const int per_row = layout.width / kBox, tiles = per_row * per_row;
    std::vector<Image> parts;
    for (int i = 0; i < per_row; ++i)
        parts.push_back(tile(channels, i * kBox, 0, kBox, kBox));
    std::optional<ImageFileStream> stream;
    int next = tiles;
    for (auto _ : state) {
        if (next == tiles) {
            state.PauseTiming();
            if (stream) stream->finish();
            stream.emplace(path, layout, kBox);
            next = 0;
            state.ResumeTiming();
        }
        Image& t = parts[next % per_row];
        t.y = (next / per_row) * kBox;
        stream->write(t);
        ++next;
    }
    stream.reset();
    std::filesystem::remove(path);
    state.counters["bytes/box"] = double(kBox * kBox * channels.size() * sizeof(float));
}

void BM_ExrAovTile(benchmark::State& state) {
    write_tiles(state, true);
}
void BM_ExrRgbTile(benchmark::State& state) {
    write_tiles(state, false);
}

// 64-row bands written into a 2048 x 2048 PNG, opened again when it is full.
void BM_PngBand(benchmark::State& state) {
    const std::vector<std::string> channels = image_channels(false);
    Image layout;
    layout.width = layout.height = 2048;
    layout.channels = channels;
    const std::filesystem::path path = temp_file("band.png");
    Image band = tile(channels, 0, 0, layout.width, kBox);
    std::optional<ImageFileStream> stream;
    int next = layout.height / kBox;
    for (auto _ : state) {
        if (next == layout.height / kBox) {
            state.PauseTiming();
            if (stream) stream->finish();
            stream.emplace(path, layout, 0);
            next = 0;
            state.ResumeTiming();
        }
        band.y = next * kBox;
        stream->write(band);
        ++next;
    }
    stream.reset();
    std::filesystem::remove(path);
}

// A box rendered elsewhere, put in place: the copy rank 0 makes of each box it receives.
void BM_QueueElsewhere(benchmark::State& state) {
    const std::vector<std::string> channels = image_channels(true);
    const Image pixels = tile(channels, 0, 0, kBox, kBox);
    const PixelRect frame{0, 0, 2048, 2048};
    std::optional<BoxQueue> queue;
    long box = -1;
    for (auto _ : state) {
        if (box < 0) {
            state.PauseTiming();
            queue.emplace(frame, 2048, 2048, kBox, channels, ImageDelivery::bands, 2,
                          [](const Image&) {});
            state.ResumeTiming();
        }
        bool must_wait = false;
        box = queue->try_take(must_wait);
        if (box >= 0) queue->done_elsewhere(static_cast<size_t>(box), pixels.pixels.data());
    }
}

}  // namespace

BENCHMARK(BM_RoomRender)
    ->Name("room/render/box")
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExrAovTile)->Name("write/exr-aov-tile")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ExrRgbTile)->Name("write/exr-rgb-tile")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PngBand)->Name("write/png-band")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_QueueElsewhere)->Name("queue/elsewhere")->Unit(benchmark::kMicrosecond);

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    // A box's render over its taking in and writing: how many render threads one writer
    // keeps up with.
    const std::string box = "room/render/box/iterations:1/manual_time";
    hcrt::bench::RatioReporter reporter({
        {"a room box's render over its EXR tile with every AOV", box, "write/exr-aov-tile", ""},
        {"a room box's render over its EXR tile, RGB", box, "write/exr-rgb-tile", ""},
        {"a room box's render over its 64-row PNG band (32 boxes)", box, "write/png-band", ""},
        {"a room box's render over putting it in place", box, "queue/elsewhere", ""},
    });
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
