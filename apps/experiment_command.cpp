// hcrt plate2: Meyer 1990's plate 2 a-h, rendered, measured against the exact integrator and
// plotted along the marked scanline.

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "apps/commands.h"
#include "apps/image_compare.h"
#include "apps/progress.h"
#include "apps/scanline.h"
#include "apps/svg_plot.h"
#include "core/error.h"
#include "core/scene/scene_loader.h"
#include "render/integrator.h"

namespace hcrt::app {
namespace {

namespace fs = std::filesystem;

struct Config {
    const char* plate;
    const char* description;
    bool large_light = false;
    bool xy_jitter = false;
    bool orientation_jitter = false;
    int adaptive_depth = 0;
    int grid = 1;
    bool light_directed = false;  // rows beyond the paper's: render/direct/light_directed.h
};

// Plate 2 of the paper (section 4). The paper does not say whether g keeps orientation
// jitter; here it does (g extends f by the 2 x 2 grid).
const Config kConfigs[] = {
    {"a", "no anti-aliasing"},
    {"b", "orientation jitter", false, false, true},
    {"c", "x-y jitter", false, true, false},
    {"d", "x-y and orientation jitter", false, true, true},
    {"e", "x-y jitter, adaptive supersampling (depth 2)", false, true, false, 2},
    {"f", "x-y and orientation jitter, adaptive (depth 2)", false, true, true, 2},
    {"g", "jittered 2x2 grid, orientation jitter, adaptive (depth 2)", false, true, true, 2, 2},
    {"h", "larger light, no anti-aliasing", true},
    {"i", "light-directed, orientation jitter", false, false, true, 0, 1, true},
    {"j", "light-directed, x-y and orientation jitter, adaptive (depth 2)", false, true, true, 2, 1,
     true},
    {"k", "light-directed, larger light, orientation jitter", true, false, true, 0, 1, true},
};

constexpr double kAdaptiveThreshold = 0.02;

Scene load(const fs::path& folder, bool large, const std::string& resolution) {
    const std::vector<SceneOverride> o = {resolution_override(resolution)};
    const fs::path file = folder / (large ? "plate2-large.json" : "plate2-thin.json");
    if (!fs::exists(file))
        throw InputError(file.string(), "",
                         "the scene file does not exist (run from the repository root, or pass "
                         "--scenes FOLDER)");
    return load_scene(file, o);
}

// The image row through world point (0, 0, 0), the centre of the occluder's shadow.
int marked_row(const Scene& scene) {
    const CameraFrame c = make_camera_frame(scene.camera);
    const Vec3 q = c.to_camera(Vec3(0.0));
    return std::clamp(static_cast<int>(0.5 * c.height - c.pixels_per_unit * q.y / q.z), 0,
                      c.height - 1);
}

// Keeps object `object` in the objectID AOV only where all eight neighbours show it too, so
// errors measure shading (the hemi-cube), not the anti-aliasing of the polygon's outline.
Image interior_of(const Image& image, int object) {
    Image out = image;
    const int id = image.channel_index("objectID");
    const float want = float(object + 1);
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            bool inside = true;
            for (int dy = -1; dy <= 1 && inside; ++dy) {
                for (int dx = -1; dx <= 1 && inside; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    inside = xx >= 0 && yy >= 0 && xx < image.width && yy < image.height &&
                             image.at(xx, yy)[id] == want;
                }
            }
            if (!inside) out.at(x, y)[id] = 0.0f;
        }
    }
    return out;
}

std::vector<double> row_luminance(const Image& image, int row) {
    std::vector<double> v;
    for (int x = 0; x < image.width; ++x)
        v.push_back(luminance(image.at(x, row)));
    return v;
}

}  // namespace

int run_plate2(const Plate2Args& args) {
    const std::string resolution = args.resolution.empty() ? "256x256" : args.resolution;
    // Both scenes load (and the resolution is checked) before anything is written.
    const Scene thin = load(args.scenes, false, resolution);
    const int width = thin.camera.width, height = thin.camera.height;
    load(args.scenes, true, resolution);
    const fs::path out = args.output;
    std::error_code ec;
    fs::create_directories(out, ec);
    if (!fs::is_directory(out))
        throw InputError(args.output, "", "cannot create the output folder");
    auto say = [&](const std::string& s) {
        if (!args.quiet) std::fprintf(stderr, "%s\n", s.c_str());
    };
    RenderOptions options;
    options.threads = args.threads;
    options.aovs = true;

    // The references: the exact integrator, 16 jittered samples per pixel.
    Image exact[2];
    for (int large = 0; large < 2; ++large) {
        Scene s = load(args.scenes, large, resolution);
        s.render.integrator = IntegratorKind::exact;
        s.render.grid = 4;
        s.render.xy_jitter = true;
        say(std::string("exact reference, ") + (large ? "large" : "thin") + " light");
        exact[large] = render_image(s, options).image;
        write_image(out / (std::string("plate2-exact-") + (large ? "large" : "thin") + ".png"),
                    exact[large]);
    }
    const int row = marked_row(thin);

    int threads_used = 0;
    double compared = 0;  // pixels in the error mask (the same for every configuration)
    std::string table =
        "| plate | configuration | n or K | time (s) | hemi-cubes | samples/pixel | RMSE | max "
        "error | "
        "mean rel. error |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
    for (const Config& c : kConfigs) {
        Plot plot;
        plot.title = std::string("plate 2 ") + c.plate + ": " + c.description + ", row " +
                     std::to_string(row);
        plot.x_label = "x (pixels)";
        plot.y_label = "luminance";
        // The light-directed rows at the default emitter resolution (n does not matter to them).
        const std::vector<int> resolutions =
            c.light_directed ? std::vector<int>{32} : std::vector<int>{32, 64};
        for (int n : resolutions) {
            Scene s = load(args.scenes, c.large_light, resolution);
            RenderSettings& r = s.render;
            r.light_directed = c.light_directed;
            r.hemicube = n;
            r.xy_jitter = c.xy_jitter;
            r.orientation_jitter = c.orientation_jitter;
            r.adaptive_depth = c.adaptive_depth;
            r.adaptive_threshold = kAdaptiveThreshold;
            r.adaptive_measure = AdaptiveMeasure::linear;  // the paper's intensity difference
            r.grid = c.grid;
            r.clip = 1.0;
            say(std::string("plate 2 ") + c.plate + ", n = " + std::to_string(n) + ": " +
                c.description);
            const RenderResult result = render_image(s, options);
            threads_used = result.stats.threads;
            const std::string name = std::string("plate2-") + c.plate + "-n" + std::to_string(n);
            write_image(out / (name + ".png"), result.image);
            // Errors on the grey polygon (object 0), away from its outline.
            const ImageErrors e = compare_images(interior_of(result.image, 0), exact[c.large_light],
                                                 0, false, name, "exact");
            char line[512];
            const std::string resolution_column =
                c.light_directed ? "K = " + std::to_string(r.emitter_resolution)
                                 : std::to_string(n);
            std::snprintf(
                line, sizeof line, "| %s | %s | %s | %.2f | %llu | %.2f | %.4f | %.4f | %.4f |\n",
                c.plate, c.description, resolution_column.c_str(), result.stats.wall_seconds,
                static_cast<unsigned long long>(result.stats.hemicubes),
                double(result.stats.samples) / result.stats.pixels, e.rmse, e.max_abs, e.mean_rel);
            table += line;
            compared = e.pixels;
            PlotSeries series{c.light_directed ? resolution_column : "n = " + std::to_string(n),
                              n == 32 ? "#d04020" : "#2060c0",
                              {},
                              {},
                              false};
            series.y = row_luminance(result.image, row);
            for (int x = 0; x < width; ++x)
                series.x.push_back(x + 0.5);
            plot.series.push_back(series);
        }
        PlotSeries ref{"exact", "#000000", {}, row_luminance(exact[c.large_light], row), true};
        for (int x = 0; x < width; ++x)
            ref.x.push_back(x + 0.5);
        plot.series.push_back(ref);
        write_text_file((out / (std::string("plate2-") + c.plate + "-scanline.svg")).string(),
                        render_svg(plot));
    }
    write_text_file((out / "plate2.md").string(),
                    "Errors on the grey polygon (the " + std::to_string(int(compared)) +
                        " pixels whose neighbours all show it; R, G, B) against the exact "
                        "integrator (16 jittered samples per pixel), row " +
                        std::to_string(row) + " plotted in plate2-*-scanline.svg. " +
                        std::to_string(width) + "x" + std::to_string(height) + " pixels, " +
                        std::to_string(threads_used) + " threads.\n\n" + table);
    say("wrote " + (out / "plate2.md").string());
    if (!args.quiet) std::fputs(table.c_str(), stdout);
    return 0;
}

}  // namespace hcrt::app
