// hcrt: the command line. Exit status 0 on success, 1 on a failure while running, 2 on bad
// input or usage. Only this layer prints.

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "apps/interrupt.h"
#include "core/error.h"
#include "core/scene/render_settings.h"

namespace {

using namespace hcrt::app;

// The `render` subcommand's options, into `a`.
CLI::App* add_render_command(CLI::App& app, RenderArgs& a) {
    CLI::App* cmd = app.add_subcommand("render", "Render a scene to an image");
    cmd->add_option("scene", a.scene, "Scene file (JSON, see docs/scene-format.md)")->required();
    cmd->add_option("-o,--output", a.output,
                    "Output image: .exr, .hdr, .pfm (linear) or .png, .jpg, .tif (clipped, sRGB)")
        ->required();
    cmd->add_option("--resolution", a.resolution, "Image size WIDTHxHEIGHT, e.g. 640x480");
    cmd->add_option("--hemicube", a.hemicube,
                    "Hemi-cube resolution n (even, " + std::to_string(hcrt::kMinHemicube) + " to " +
                        std::to_string(hcrt::kMaxHemicube) + ")");
    cmd->add_option("--integrator", a.integrator,
                    "hemicube (the paper's method), exact (the reference) or auto (per light, "
                    "the cheaper)")
        ->check(CLI::IsMember(std::vector<std::string>(hcrt::kIntegratorNames.begin(),
                                                       hcrt::kIntegratorNames.end())));
    cmd->add_option("--threads", a.threads,
                    "Worker threads (default: all; 1 renders serially; 0 is all)")
        ->check(CLI::Range(0, 4096));
    cmd->add_option("--seed", a.seed, "Seed of every random number");
    cmd->add_option("--set", a.sets, "Override a setting: render.KEY=VALUE or camera.KEY=VALUE")
        ->take_all();
    cmd->add_option("--crop", a.crop,
                    "Render and write only pixels X0,Y0,X1,Y1 (in EXR placed in the full frame)")
        ->delimiter(',')
        ->expected(4);
    cmd->add_option("--vsp", a.vsp, "Visible-surface processor: raster (default) or embree")
        ->check(CLI::IsMember({"raster", "embree"}));
    cmd->add_flag("--aov", a.aovs,
                  "Add AOVs (position, normal, albedo, IDs, depth), see docs/outputs.md");
    cmd->add_option("--scanline", a.scanline,
                    "Write the intensity along image row Y as Y=FILE (.csv or .svg)");
    cmd->add_flag("--checkpoint", a.checkpoint,
                  "Keep finished boxes in OUTPUT.checkpoint; run the same command again to "
                  "resume an interrupted render");
    cmd->add_flag("-q,--quiet", a.quiet, "No progress and no statistics");
    return cmd;
}

// The `info` subcommand's options, into `a`.
CLI::App* add_info_command(CLI::App& app, InfoArgs& a) {
    CLI::App* cmd =
        app.add_subcommand("info", "Describe a scene: objects, polygons, emitters, bounds, memory");
    cmd->add_option("scene", a.scene, "Scene file")->required();
    cmd->add_option("--resolution", a.resolution,
                    "Image size WIDTHxHEIGHT for the memory estimate");
    cmd->add_option("--set", a.sets, "Override a setting, as for render")->take_all();
    cmd->add_flag("--aov", a.aovs, "Estimate the memory of a render with --aov");
    return cmd;
}

// The `compare` subcommand's options, into `a`.
CLI::App* add_compare_command(CLI::App& app, CompareArgs& a) {
    CLI::App* cmd =
        app.add_subcommand("compare", "Compare two images: RMSE, mean and maximum errors");
    cmd->add_option("a", a.a, "Image (e.g. the hemi-cube render, .exr)")->required();
    cmd->add_option("b", a.b, "Reference image (e.g. --set render.integrator=exact)")->required();
    cmd->add_option("--mask", a.mask, "Only pixels whose objectID AOV (in A) is this object index");
    cmd->add_flag("--interior", a.interior,
                  "Only pixels whose 3x3 neighbourhood is one polygon (polygonID AOV in "
                  "A) and not a light");
    cmd->add_option("--error-image", a.error_image, "Write |A - B| to this image");
    cmd->add_flag("--csv", a.csv, "One line of comma-separated values");
    return cmd;
}

// The `plate2` subcommand's options, into `a`.
CLI::App* add_plate2_command(CLI::App& app, Plate2Args& a) {
    CLI::App* cmd =
        app.add_subcommand("plate2",
                           "Reproduce plate 2 a-h of Meyer 1990: images, scanline plots, errors "
                           "against the exact integrator");
    cmd->add_option("--scenes", a.scenes, "Folder with plate2-thin.json and plate2-large.json");
    cmd->add_option("-o,--output", a.output, "Output folder");
    cmd->add_option("--resolution", a.resolution, "Image size WIDTHxHEIGHT (default 256x256)");
    cmd->add_option("--threads", a.threads, "Worker threads (default: all)")
        ->check(CLI::Range(0, 4096));
    cmd->add_flag("-q,--quiet", a.quiet, "No progress lines and no table on stdout");
    return cmd;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace hcrt::app;
    install_interrupt_handlers();
    CLI::App app{"hcrt: hemi-cube ray tracing (Meyer 1990) on the CPU"};
    app.set_version_flag("--version", std::string("hcrt ") + HCRT_VERSION);
    app.require_subcommand(1);
    app.failure_message(CLI::FailureMessage::help);

    RenderArgs render;
    InfoArgs info;
    CompareArgs compare;
    Plate2Args plate2;
    CLI::App* render_cmd = add_render_command(app, render);
    CLI::App* info_cmd = add_info_command(app, info);
    CLI::App* compare_cmd = add_compare_command(app, compare);
    CLI::App* plate2_cmd = add_plate2_command(app, plate2);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "hcrt: %s\n", e.what());
        std::fprintf(stderr, "Run 'hcrt --help' or 'hcrt %s --help' for usage.\n",
                     app.get_subcommands().empty() ? "COMMAND"
                                                   : app.get_subcommands()[0]->get_name().c_str());
        return kExitBadInput;
    }

    try {
        if (render_cmd->parsed()) return run_render(render);
        if (info_cmd->parsed()) return run_info(info);
        if (compare_cmd->parsed()) return run_compare(compare);
        if (plate2_cmd->parsed()) return run_plate2(plate2);
    } catch (const hcrt::InputError& e) {
        std::fprintf(stderr, "hcrt: %s\n", e.what());
        // Nothing is written yet, so nothing needs unwinding: _Exit ends at once.
        std::fflush(stdout);
        std::fflush(stderr);
        std::_Exit(kExitBadInput);
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "hcrt: out of memory\n");
        return kExitFailure;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "hcrt: error: %s\n", e.what());
        return kExitFailure;
    }
    return kExitBadInput;
}
