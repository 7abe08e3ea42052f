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

int main(int argc, char** argv) {
    using namespace hcrt::app;
    install_interrupt_handlers();
    CLI::App app{"hcrt: hemi-cube ray tracing (Meyer 1990) on the CPU"};
    app.set_version_flag("--version", std::string("hcrt ") + HCRT_VERSION);
    app.require_subcommand(1);
    app.failure_message(CLI::FailureMessage::help);

    RenderArgs render;
    CLI::App* render_cmd = app.add_subcommand("render", "Render a scene to an image");
    render_cmd->add_option("scene", render.scene, "Scene file (JSON, see docs/scene-format.md)")
        ->required();
    render_cmd
        ->add_option("-o,--output", render.output,
                     "Output image: .exr, .hdr, .pfm (linear) or .png, .jpg, .tif (clipped, sRGB)")
        ->required();
    render_cmd->add_option("--resolution", render.resolution,
                           "Image size WIDTHxHEIGHT, e.g. 640x480");
    render_cmd->add_option("--hemicube", render.hemicube,
                           "Hemi-cube resolution n (even, 8 to 512)");
    render_cmd
        ->add_option("--integrator", render.integrator,
                     "hemicube (the paper's method), exact (the reference) or auto (per light, "
                     "the cheaper)")
        ->check(CLI::IsMember({"hemicube", "exact", "auto"}));
    render_cmd
        ->add_option("--threads", render.threads,
                     "Worker threads (default: all; 1 renders serially; 0 is all)")
        ->check(CLI::Range(0, 4096));
    render_cmd->add_option("--seed", render.seed, "Seed of every random number");
    render_cmd
        ->add_option("--set", render.sets,
                     "Override a setting: render.KEY=VALUE or camera.KEY=VALUE")
        ->take_all();
    render_cmd
        ->add_option("--crop", render.crop,
                     "Render and write only pixels X0,Y0,X1,Y1 (in EXR placed in the full frame)")
        ->delimiter(',')
        ->expected(4);
    render_cmd
        ->add_option("--vsp", render.vsp, "Visible-surface processor: raster (default) or embree")
        ->check(CLI::IsMember({"raster", "embree"}));
    render_cmd->add_flag("--aov", render.aovs,
                         "Add AOVs (position, normal, albedo, IDs, depth), see docs/outputs.md");
    render_cmd->add_option("--scanline", render.scanline,
                           "Write the intensity along image row Y as Y=FILE (.csv or .svg)");
    render_cmd->add_flag("-q,--quiet", render.quiet, "No progress and no statistics");

    InfoArgs info;
    CLI::App* info_cmd =
        app.add_subcommand("info", "Describe a scene: objects, polygons, emitters, bounds, memory");
    info_cmd->add_option("scene", info.scene, "Scene file")->required();
    info_cmd->add_option("--resolution", info.resolution,
                         "Image size WIDTHxHEIGHT for the memory estimate");
    info_cmd->add_option("--set", info.sets, "Override a setting, as for render")->take_all();
    info_cmd->add_flag("--aov", info.aovs, "Estimate the memory of a render with --aov");

    CompareArgs compare;
    CLI::App* compare_cmd =
        app.add_subcommand("compare", "Compare two images: RMSE, mean and maximum errors");
    compare_cmd->add_option("a", compare.a, "Image (e.g. the hemi-cube render, .exr)")->required();
    compare_cmd->add_option("b", compare.b, "Reference image (e.g. --set render.integrator=exact)")
        ->required();
    compare_cmd->add_option("--mask", compare.mask,
                            "Only pixels whose objectID AOV (in A) is this object index");
    compare_cmd->add_flag("--interior", compare.interior,
                          "Only pixels whose 3x3 neighbourhood is one polygon (polygonID AOV in "
                          "A) and not a light");
    compare_cmd->add_option("--error-image", compare.error_image, "Write |A - B| to this image");
    compare_cmd->add_flag("--csv", compare.csv, "One line of comma-separated values");

    Plate2Args plate2;
    CLI::App* plate2_cmd =
        app.add_subcommand("plate2",
                           "Reproduce plate 2 a-h of Meyer 1990: images, scanline plots, errors "
                           "against the exact integrator");
    plate2_cmd->add_option("--scenes", plate2.scenes,
                           "Folder with plate2-thin.json and plate2-large.json");
    plate2_cmd->add_option("-o,--output", plate2.output, "Output folder");
    plate2_cmd->add_option("--resolution", plate2.resolution,
                           "Image size WIDTHxHEIGHT (default 256x256)");
    plate2_cmd->add_option("--threads", plate2.threads, "Worker threads (default: all)")
        ->check(CLI::Range(0, 4096));
    plate2_cmd->add_flag("-q,--quiet", plate2.quiet, "No progress lines and no table on stdout");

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
