#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include <tbb/info.h>

#include "apps/commands.h"
#include "apps/interrupt.h"
#include "apps/progress.h"
#include "apps/scanline.h"
#include "core/error.h"
#include "core/file_read.h"
#include "core/image/image.h"
#include "core/random.h"
#include "core/scene/scene_loader.h"
#include "raster/simd.h"
#include "render/distributed/distributed.h"
#include "render/indirect/radiosity.h"
#include "render/integrator.h"
#include "render/memory_estimate.h"
#include "render/output/checkpoint.h"

namespace hcrt::app {
namespace {

// Above these a render says how big it is before it starts.
constexpr size_t kManyTriangles = 1'000'000;
constexpr double kMuchMemory = 2e9;

std::vector<SceneOverride> overrides_from(const RenderArgs& args) {
    std::vector<SceneOverride> o;
    if (!args.resolution.empty()) o.push_back(resolution_override(args.resolution));
    // A number as typed: the scene's checks then name the option and the text.
    auto number = [](const std::string& option, const std::string& text) {
        if (text.empty() || text.find_first_not_of("+-0123456789.eE") != std::string::npos) {
            throw InputError("", option + " " + text, "expected a number");
        }
        return text;
    };
    if (!args.hemicube.empty()) {
        o.push_back({"render.hemicube", number("--hemicube", args.hemicube),
                     "--hemicube " + args.hemicube});
    }
    if (!args.integrator.empty()) {
        o.push_back({"render.integrator", "\"" + args.integrator + "\"",
                     "--integrator " + args.integrator});
    }
    if (!args.seed.empty())
        o.push_back({"render.seed", number("--seed", args.seed), "--seed " + args.seed});
    for (const std::string& s : args.sets)
        o.push_back(parse_override(s));
    return o;
}

void print_stats(const RenderStats& s, const Scene& scene, const std::string& output) {
    const double wall = s.wall_seconds;
    // A pre-pass read back from a checkpoint took its time in the render that solved it.
    const auto prepass_time = [&s](double seconds) {
        return s.prepass_restored ? std::string("from the checkpoint") : format_duration(seconds);
    };
    std::fprintf(stderr, "wrote %s (%dx%d)\n", output.c_str(), scene.camera.width,
                 scene.camera.height);
    std::fprintf(stderr, "  wall time      %s with %d thread%s (%s kernels)\n",
                 format_duration(wall).c_str(), s.threads, s.threads == 1 ? "" : "s",
                 simd::instruction_set());
    if (scene.render.integrator == IntegratorKind::automatic) {
        std::fprintf(stderr,
                     "  direct light   %llu exact (emitter, point) terms, %llu light-directed "
                     "hemi-cubes\n",
                     static_cast<unsigned long long>(s.exact_evaluations),
                     static_cast<unsigned long long>(s.hemicubes));
    } else if (s.exact_evaluations > 0) {
        std::fprintf(stderr, "  exact direct   %llu point evaluations (%.0f per second)\n",
                     static_cast<unsigned long long>(s.exact_evaluations),
                     s.exact_evaluations / wall);
    } else {
        std::fprintf(stderr, "  hemi-cubes     %llu (%.0f per second), n = %d\n",
                     static_cast<unsigned long long>(s.hemicubes), s.hemicubes / wall,
                     scene.render.hemicube);
    }
    if ((scene.render.light_directed || scene.render.integrator == IntegratorKind::automatic) &&
        s.hemicubes > 0) {
        std::fprintf(
            stderr,
            "  windows        %llu (%.2f per hemi-cube, %.0f pixels per hemi-cube; %llu "
            "seen whole by their shafts, %llu clear and %llu umbra by their outlines), "
            "K = %d\n",
            static_cast<unsigned long long>(s.windows), double(s.windows) / s.hemicubes,
            double(s.window_pixels) / s.hemicubes, static_cast<unsigned long long>(s.windows_clear),
            static_cast<unsigned long long>(s.windows_outline_clear),
            static_cast<unsigned long long>(s.windows_umbra), scene.render.emitter_resolution);
        if (s.shaft_cubes > 0)
            std::fprintf(stderr, "  shafts         %llu cubes x emitters kept, %s\n",
                         static_cast<unsigned long long>(s.shaft_cubes),
                         format_bytes(double(s.shaft_bytes)).c_str());
    }
    if (s.radiosity.patches > 0) {
        std::fprintf(stderr,
                     "  radiosity      %zu patches, %zu form factors, %d iterations (residual "
                     "%.2g), %s; %llu gathers, n = %d\n",
                     s.radiosity.patches, s.radiosity.form_factors, s.radiosity.iterations,
                     s.radiosity.residual, prepass_time(s.radiosity.seconds).c_str(),
                     static_cast<unsigned long long>(s.gathers), scene.render.gather_hemicube);
    }
    if (s.irradiance.records > 0) {
        const double points = double(s.gathers + s.interpolated);
        std::fprintf(stderr,
                     "  irradiance     %zu records (of %zu lattice points, %d levels), %s; "
                     "%.1f%% of %llu points interpolated\n",
                     s.irradiance.records, s.irradiance.candidates, s.irradiance.levels,
                     prepass_time(s.irradiance.seconds).c_str(),
                     points > 0 ? 100.0 * double(s.interpolated) / points : 0.0,
                     static_cast<unsigned long long>(s.gathers + s.interpolated));
    }
    std::fprintf(stderr, "  frusta         %llu\n", static_cast<unsigned long long>(s.frusta));
    std::fprintf(stderr, "  samples        %llu (%.2f per pixel), %llu adaptive subdivisions\n",
                 static_cast<unsigned long long>(s.samples),
                 s.pixels ? double(s.samples) / s.pixels : 0.0,
                 static_cast<unsigned long long>(s.subdivisions));
    std::fprintf(
        stderr,
        "  primary hits   %llu from item buffers, %llu from neighbouring IDs, %llu ray cast\n",
        static_cast<unsigned long long>(s.primary_item_buffer),
        static_cast<unsigned long long>(s.primary_candidates),
        static_cast<unsigned long long>(s.primary_ray_cast));
    std::fprintf(stderr, "  triangles      %llu submitted, %llu rasterized, %llu pixels written\n",
                 static_cast<unsigned long long>(s.raster.triangles_submitted),
                 static_cast<unsigned long long>(s.raster.triangles_setup),
                 static_cast<unsigned long long>(s.raster.pixels_written));
    std::fprintf(stderr, "  thread time    %s item-buffer boxes, %s shading\n",
                 format_duration(s.item_buffer_seconds).c_str(),
                 format_duration(s.shading_seconds).c_str());
}

}  // namespace

SceneOverride resolution_override(const std::string& text) {
    const size_t x = text.find_first_of("xX");
    const auto digits = [](const std::string& s) {
        return !s.empty() && s.size() < 10 &&
               s.find_first_not_of("0123456789-") == std::string::npos;
    };
    if (x == std::string::npos || !digits(text.substr(0, x)) || !digits(text.substr(x + 1))) {
        throw InputError("", "--resolution " + text, "expected WIDTHxHEIGHT, e.g. 640x480");
    }
    // The scene's own checks then give the range, naming the option.
    return {"camera.resolution", "[" + text.substr(0, x) + "," + text.substr(x + 1) + "]",
            "--resolution " + text};
}

void print_warnings(const std::vector<std::string>& warnings) {
    for (const std::string& w : warnings)
        std::fprintf(stderr, "hcrt: %s\n", w.c_str());
}

namespace {

// --crop as a rectangle of the frame, checked.
std::optional<PixelRect> crop_of(const RenderArgs& args, const Scene& scene) {
    if (args.crop.empty()) return std::nullopt;
    const auto& c = args.crop;
    if (c[0] < 0 || c[1] < 0 || c[2] > scene.camera.width || c[3] > scene.camera.height ||
        c[0] >= c[2] || c[1] >= c[3]) {
        throw InputError(
            "", "--crop",
            "expected X0,Y0,X1,Y1 with 0 <= X0 < X1 <= " + std::to_string(scene.camera.width) +
                " and 0 <= Y0 < Y1 <= " + std::to_string(scene.camera.height));
    }
    return PixelRect{c[0], c[1], c[2], c[3]};
}

// --scanline's row, inside the image and the crop.
void check_scanline(const Scanline& scanline, const std::optional<PixelRect>& crop,
                    const Scene& scene) {
    if (crop && (scanline.row < crop->y0 || scanline.row >= crop->y1)) {
        throw InputError("", "--scanline",
                         "row " + std::to_string(scanline.row) + " is outside the crop (rows " +
                             std::to_string(crop->y0) + " to " + std::to_string(crop->y1 - 1) +
                             ")");
    }
    if (scanline.row >= scene.camera.height) {
        throw InputError("", "--scanline",
                         "row " + std::to_string(scanline.row) + " is outside the image (height " +
                             std::to_string(scene.camera.height) + ")");
    }
}

// Refuses, before any long work, a render whose radiosity or whole could not fit in this
// machine's memory, and says the size of a huge one.
void check_memory(const RenderArgs& args, const Scene& scene, int threads,
                  const std::optional<PixelRect>& crop, bool quiet) {
    if (scene.render.indirect == IndirectKind::radiosity) {
        const size_t patches = radiosity_patch_count(scene, radiosity_patch_size(scene));
        const double bytes = radiosity_bytes_bound(patches, RadiosityParams{}.hemicube);
        if (bytes > kMaxRadiosityBytes) {
            char text[320];
            std::snprintf(text, sizeof text,
                          "radiosity over %zu patches (at least one a triangle) could need up "
                          "to %.1f GB for its form factors, more than %.0f GB: raise "
                          "render.patch_size, or render this scene without it",
                          patches, bytes / 1e9, kMaxRadiosityBytes / 1e9);
            throw InputError(args.scene, "render.indirect", text);
        }
    }
    const MemoryEstimate memory = estimate_memory(scene, args.aovs, threads, crop);
    const double physical = physical_memory_bytes();
    if (physical > 0 && memory.total > physical) {
        throw InputError(args.scene, "",
                         "the render would take about " + format_bytes(memory.total) +
                             " of memory (" + std::to_string(scene.triangles.size()) +
                             " triangles), more than this machine's " + format_bytes(physical));
    }
    if (!quiet && (scene.triangles.size() >= kManyTriangles || memory.total >= kMuchMemory)) {
        std::fprintf(stderr, "hcrt: %s: %zu triangles; the render will take about %s of memory\n",
                     args.scene.c_str(), scene.triangles.size(),
                     format_bytes(memory.total).c_str());
    }
}

// An MPI job's ranks agree that they loaded the same scene, then each takes its part: rank 0
// serves boxes, the others take them; the pre-passes are split over all. Returns an exit
// status when the job ends here (a rank's bad input, or scenes that differ).
std::optional<int> join_job(Distributed& job, const Scene& scene, int threads,
                            RenderOptions& options, bool& agreed) {
    // Every rank has its input checked, and the same scene, before any renders.
    const std::string verdict = job.agree("", scene_fingerprint(scene));
    agreed = true;
    if (!verdict.empty()) {
        if (verdict != "-") std::fprintf(stderr, "hcrt: %s\n", verdict.c_str());
        end_silently_on_signals();
        return kExitBadInput;
    }
    const int all_threads = job.sum_to_root(threads);
    if (job.root()) {
        options.serve = job.server();
        options.stream.threads_elsewhere = all_threads - threads;
    } else {
        options.exchange = &job.exchange();
    }
    // The radiosity pre-pass's rows and the irradiance cache's records are split over the
    // ranks.
    options.prepass_part = job.rank();
    options.prepass_parts = job.size();
    Distributed* j = &job;
    options.prepass_share = [j](std::vector<double>& values, const std::vector<int>& counts) {
        j->all_gather(values, counts);
    };
    return std::nullopt;
}

// --checkpoint: what the render finished before (read by rank 0) and where what it finishes
// now is kept (rank 0 writes it).
struct CheckpointRun {
    std::filesystem::path path;
    std::optional<CheckpointContents> stored;
    std::unique_ptr<CheckpointWriter> writer;
    std::vector<double> prepass;  // every rank's copy of a stored pre-pass
};

// A checkpoint's render: its scene and settings (as an MPI job's ranks agree on them), what
// the command line changes about the pixels, and the build and kernels that render them (the
// rasterizer's kernels for each instruction set round alike only within that set).
uint64_t checkpoint_fingerprint(const RenderArgs& args, const Scene& scene, const PixelRect& crop) {
    constexpr uint64_t kFormat = 1;
    uint64_t h = hash_combine(scene_fingerprint(scene), kFormat);
    for (const std::string& text :
         {std::string(HCRT_VERSION), std::string(simd::instruction_set())})
        h = hash_combine(h, std::hash<std::string>{}(text));
    for (const int v :
         {int(args.aovs), int(args.vsp == "embree"), crop.x0, crop.y0, crop.x1, crop.y1})
        h = hash_combine(h, static_cast<uint64_t>(v));
    return h;
}

// Rank 0 reads the checkpoint, if there is one, refusing one of another render or one whose
// boxes do not fit, and opens it to append to; the render then delivers the stored boxes in
// their turn and keeps the others as they finish.
void open_checkpoint(const RenderArgs& args, const Scene& scene, bool quiet, RenderOptions& options,
                     CheckpointRun& ck) {
    const PixelRect crop =
        options.crop.value_or(PixelRect{0, 0, scene.camera.width, scene.camera.height});
    const std::vector<PixelRect> boxes = BoxQueue::frame_boxes(
        crop, scene.camera.width, scene.camera.height, item_buffer_box_size(scene.render));
    const size_t channels = image_channels(args.aovs).size();
    const uint64_t fingerprint = checkpoint_fingerprint(args, scene, crop);
    ck.path = checkpoint_path(args.output);
    ck.stored = read_checkpoint(ck.path, fingerprint, boxes.size(), channels);
    if (ck.stored) {
        for (const auto& [i, pixels] : ck.stored->boxes) {
            const PixelRect k = BoxQueue::kept_part(boxes[i], crop);
            const size_t kept = size_t(k.x1 - k.x0) * size_t(k.y1 - k.y0) * channels;
            if (pixels.size() != kept) {
                throw InputError(ck.path.string(), "box " + std::to_string(i),
                                 "holds " + std::to_string(pixels.size()) + " values where " +
                                     std::to_string(kept) +
                                     " were expected: the checkpoint is damaged (remove it "
                                     "to start again)");
            }
        }
        if (!quiet) {
            std::fprintf(stderr, "hcrt: resuming from %s: %zu of %zu boxes done%s%s\n",
                         ck.path.string().c_str(), ck.stored->boxes.size(), boxes.size(),
                         ck.stored->prepass ? ", the pre-pass solved" : "",
                         ck.stored->dropped_tail ? "; its damaged last record was dropped" : "");
        }
    }
    ck.writer = std::make_unique<CheckpointWriter>(ck.path, fingerprint, boxes.size(), channels,
                                                   ck.stored ? &*ck.stored : nullptr);
    if (ck.stored) {
        const std::map<size_t, std::vector<float>>* stored = &ck.stored->boxes;
        options.stored_box = [stored](size_t i) -> const float* {
            const auto it = stored->find(i);
            return it == stored->end() ? nullptr : it->second.data();
        };
    }
    CheckpointWriter* w = ck.writer.get();
    options.box_done = [w](size_t i, const float* pixels, size_t count) {
        w->add_box(i, pixels, count);
    };
}

// The pre-pass a checkpoint holds, given to every rank; or, where it holds none, the one
// solved now kept in it.
void share_checkpoint_prepass(const Scene& scene, Distributed* job, RenderOptions& options,
                              CheckpointRun& ck) {
    if (scene.render.indirect != IndirectKind::radiosity) return;
    if (ck.stored && ck.stored->prepass) ck.prepass = *ck.stored->prepass;
    if (job) job->broadcast(ck.prepass);
    if (!ck.prepass.empty()) {
        options.prepass_restored = &ck.prepass;
    } else if (ck.writer) {
        CheckpointWriter* w = ck.writer.get();
        options.prepass_save = [w](const std::vector<double>& values) { w->add_prepass(values); };
    }
}

// Where the image goes as it is rendered: to its file (rank 0), tile by tile or band by band,
// and --scanline's row gathered from the parts that hold it.
struct ImageOutput {
    Image layout;
    std::optional<ImageFileStream> file;
    Image row;
};

void open_output(const RenderArgs& args, const Scene& scene, const std::optional<Scanline>& line,
                 bool root, RenderOptions& options, ImageOutput& out) {
    const PixelRect kept =
        options.crop.value_or(PixelRect{0, 0, scene.camera.width, scene.camera.height});
    Image& layout = out.layout;
    layout.width = kept.x1 - kept.x0;
    layout.height = kept.y1 - kept.y0;
    layout.x = kept.x0;
    layout.y = kept.y0;
    layout.full_width = scene.camera.width;
    layout.full_height = scene.camera.height;
    layout.channels = image_channels(args.aovs);
    const int box = item_buffer_box_size(scene.render);
    const bool tiled = tiled_for(image_format_for(args.output), layout, box);
    if (root) out.file.emplace(args.output, layout, tiled ? box : 0);
    if (line) {
        out.row = make_image(layout.width, 1, layout.channels);
        out.row.x = layout.x;
        out.row.y = line->row;
    }
    options.stream.delivery = tiled ? ImageDelivery::tiles : ImageDelivery::bands;
    if (!root) return;
    const std::optional<int> row = line ? std::optional<int>(line->row) : std::nullopt;
    options.stream.write = [&out, row](const Image& part) {
        out.file->write(part);
        if (row && *row >= part.y && *row < part.y + part.height) {
            for (int x = 0; x < part.width; ++x) {
                std::copy_n(part.at(x, *row - part.y), part.channel_count(),
                            out.row.at(part.x - out.row.x + x, 0));
            }
        }
    };
}

// A rank other than 0 whose render failed tells rank 0, which prints why and ends the job; it
// waits for that (at most a minute, should rank 0 never do it).
[[noreturn]] void end_failed_rank(Distributed& job, const std::string& why) {
    job.failed(why);
    std::this_thread::sleep_for(std::chrono::seconds(60));
    std::_Exit(kExitFailure);
}

// Renders with progress bars, where signals stop the render within a pixel; outside it they
// end hcrt at once. So they do in an MPI job throughout: a rank that has died leaves MPI calls
// that never return, and mpirun, which ends the job on a signal, does not wait long. An
// interrupted render, or a failed one in a job, leaves no file and ends the process here.
RenderResult render_interruptibly(const RenderArgs& args, const Scene& scene,
                                  RenderOptions& options, Distributed* job, bool quiet,
                                  ImageOutput& out) {
    const bool root = !job || job->root();
    Progress prepass("radiosity pre-pass of " + args.scene, quiet);
    Progress progress("rendering " + args.scene, quiet);
    RenderResult result;
    std::optional<PollInterrupts> polling;
    if (!job) polling.emplace();
    options.cancel = &interrupt_flag();
    options.prepass_progress = [&](double fraction) {
        prepass.update(fraction);
        if (fraction >= 1.0) prepass.finish();
    };
    options.progress = [&](double fraction) {
        progress.update(fraction);
        return true;
    };
    bool cancelled = false;
    try {
        result = render_image(scene, options);
    } catch (const RenderCancelled&) {
        cancelled = true;
    } catch (const std::exception& e) {
        if (!job) throw;
        // One rank's failure ends the job: rank 0 says why and leaves no image.
        if (!root) end_failed_rank(*job, e.what());
        out.file.reset();
        std::fprintf(stderr, "hcrt: error: %s; no image written\n", e.what());
        std::fflush(stderr);
        job->abort(kExitFailure);
    }
    if (cancelled || interrupt_flag().load()) {
        prepass.finish();
        progress.finish();
        out.file.reset();  // removes the partial file
        if (root) {
            std::fprintf(
                stderr, "hcrt: interrupted; no image written%s\n",
                args.checkpoint ? " (run the same command to resume from the checkpoint)" : "");
        }
        std::fflush(stderr);
        std::_Exit(1);
    }
    progress.finish();
    return result;
}

// The render, in this process alone (job null) or as one rank of an MPI job: rank 0 writes
// the image and prints; the other ranks render the boxes it hands them, silently.
int render(const RenderArgs& args, Distributed* job, bool& agreed) {
    const bool root = !job || job->root();
    const bool quiet = args.quiet || !root;
    if (!root) silence_interrupts();
    if (job && root) interrupts_end_a_job();
    if (root) check_output_path(args.output);
    std::optional<Scanline> scanline;
    if (!args.scanline.empty()) scanline = parse_scanline_option(args.scanline);
    const Scene scene = load_scene(args.scene, overrides_from(args));
    if (!quiet) print_warnings(scene.warnings);
    RenderOptions options;
    options.threads = args.threads;
    options.crop = crop_of(args, scene);
    const int threads = args.threads > 0 ? args.threads : tbb::info::default_concurrency();
    check_memory(args, scene, threads, options.crop, quiet);
    options.aovs = args.aovs;
    options.vsp = args.vsp == "embree" ? VspKind::embree : VspKind::raster;
    if (scanline) check_scanline(*scanline, options.crop, scene);
    CheckpointRun checkpoint;
    if (args.checkpoint && root) open_checkpoint(args, scene, quiet, options, checkpoint);
    if (job) {
        if (const auto status = join_job(*job, scene, threads, options, agreed)) return *status;
    }
    if (args.checkpoint) share_checkpoint_prepass(scene, job, options, checkpoint);
    ImageOutput out;
    open_output(args, scene, scanline, root, options, out);
    RenderResult result = render_interruptibly(args, scene, options, job, quiet, out);
    if (job) {
        if (!root) job->finished();
        result.stats = job->sum_to_root(result.stats);
        if (!root) return 0;
    }
    out.file->finish();
    if (checkpoint.writer) checkpoint.writer->remove();  // the image is whole
    if (scanline) write_scanline(*scanline, out.row, args.scene);
    if (!quiet) print_stats(result.stats, scene, args.output);
    return 0;
}

}  // namespace

int run_render(const RenderArgs& args) {
    const std::unique_ptr<Distributed> job = Distributed::join_if_launched();
    bool agreed = false;
    try {
        return render(args, job.get(), agreed);
    } catch (const InputError& e) {
        if (!job || agreed) throw;
        // The other ranks wait in agree() for this one's verdict.
        const std::string verdict = job->agree(e.what(), 0);
        if (verdict != "-") std::fprintf(stderr, "hcrt: %s\n", verdict.c_str());
        end_silently_on_signals();
        return kExitBadInput;
    }
}

}  // namespace hcrt::app
