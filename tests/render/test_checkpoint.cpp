// Checkpoints (render/output/checkpoint.h): a render given back some of its boxes and its
// pre-pass from before gives the same pixels; the file keeps what was written and refuses,
// or cuts off, what it cannot trust.

#include <doctest/doctest.h>

#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "core/error.h"
#include "render/integrator.h"
#include "render/output/checkpoint.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;
namespace fs = std::filesystem;

namespace {

// A room lit by one lamp, with radiosity and the irradiance cache; boxes of 8 pixels, so
// that its 40 x 24 pixels are 15 boxes.
Scene checkpoint_scene() {
    return scene_from_json(
        R"({"camera": {"eye": [0, 0.8, -1.8], "look_at": [0, 0.6, 0], "fov": 70, "resolution": [40, 24]},
            "render": {"indirect": "radiosity", "patch_size": 0.5, "box": 8, "hemicube": 16},
            "materials": {"wall": {"diffuse": [0.6, 0.5, 0.4]}, "lamp": {"emission": [4, 4, 4]}},
            "objects": [{"type": "box", "material": "wall", "min": [-1, 0, -2], "max": [1, 1.5, 1]},
                        {"type": "polygon", "material": "lamp",
                         "vertices": [[-0.2, 1.49, -0.2], [-0.2, 1.49, 0.2], [0.2, 1.49, 0.2], [0.2, 1.49, -0.2]]}]})");
}

fs::path scratch_file(const std::string& name) {
    return fs::temp_directory_path() /
           ("hcrt_test_checkpoint_" + std::to_string(::getpid()) + name);
}

}  // namespace

TEST_CASE("checkpoint: stored boxes and pre-pass give the same pixels as one whole render") {
    const Scene scene = checkpoint_scene();
    RenderOptions options;
    options.threads = 2;
    std::map<size_t, std::vector<float>> boxes;
    std::vector<double> prepass;
    options.box_done = [&](size_t i, const float* pixels, size_t count) {
        boxes[i].assign(pixels, pixels + count);
    };
    options.prepass_save = [&](const std::vector<double>& v) { prepass = v; };
    const RenderResult whole = render_image(scene, options);
    REQUIRE(boxes.size() == 15);
    REQUIRE(whole.stats.irradiance.records > 0);
    REQUIRE(prepass.size() > 100);

    // The second render is given every other box and the pre-pass: it renders only the rest
    // and solves nothing, so its records are the first render's.
    RenderOptions resumed;
    resumed.threads = 2;
    resumed.prepass_restored = &prepass;
    resumed.stored_box = [&](size_t i) -> const float* {
        return i % 2 == 0 ? boxes[i].data() : nullptr;
    };
    size_t rendered = 0;
    resumed.box_done = [&](size_t i, const float*, size_t) {
        CHECK(i % 2 == 1);
        ++rendered;
    };
    const RenderResult again = render_image(scene, resumed);
    CHECK(rendered == 7);
    CHECK(again.stats.boxes == 7);
    CHECK(again.stats.irradiance.records == whole.stats.irradiance.records);
    CHECK(again.image.pixels == whole.image.pixels);

    // A pre-pass of another scene does not fit its patches, and is refused.
    std::vector<double> wrong = prepass;
    wrong.pop_back();
    resumed.prepass_restored = &wrong;
    CHECK_THROWS_AS(render_image(scene, resumed), std::runtime_error);
}

TEST_CASE("checkpoint: the file reads back its records, and cuts off a torn or damaged tail") {
    const fs::path path = scratch_file(".ckp");
    const std::vector<float> a{1, 2, 3, 4, 5, 6}, b{7, 8, 9};
    {
        CheckpointWriter w(path, 42, 5, 3, nullptr);
        w.add_box(3, a.data(), a.size());
        w.add_prepass({0.5, 0.25});
        w.add_box(0, b.data(), b.size());
    }
    auto read = [&] { return read_checkpoint(path, 42, 5, 3); };
    {
        const auto c = read();
        REQUIRE(c);
        CHECK_FALSE(c->dropped_tail);
        CHECK(c->boxes.size() == 2);
        CHECK(c->boxes.at(3) == a);
        CHECK(c->boxes.at(0) == b);
        CHECK(c->prepass == std::vector<double>{0.5, 0.25});
        CHECK(c->valid_bytes == fs::file_size(path));
    }
    // The last record torn (the process killed while it wrote): the rest is kept.
    const uintmax_t whole = fs::file_size(path);
    fs::resize_file(path, whole - 5);
    {
        const auto c = read();
        REQUIRE(c);
        CHECK(c->dropped_tail);
        CHECK(c->boxes.size() == 1);
        CHECK(c->prepass);
        // Appending after the cut: the new record follows the last whole one.
        CheckpointWriter w(path, 42, 5, 3, &*c);
        w.add_box(0, b.data(), b.size());
    }
    {
        const auto c = read();
        REQUIRE(c);
        CHECK_FALSE(c->dropped_tail);
        CHECK(c->boxes.size() == 2);
        CHECK(fs::file_size(path) == whole);
    }
    // Fewer bytes than a record's kind: torn as well.
    std::ofstream(path, std::ios::app | std::ios::binary) << std::string("\x01\x00", 2);
    {
        const auto c = read();
        REQUIRE(c);
        CHECK(c->dropped_tail);
        CHECK(c->boxes.size() == 2);
        CHECK(c->valid_bytes == whole);
    }
    // A byte changed inside the first record: nothing from there on is trusted.
    {
        std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(24 + 16 + 4);
        f.put('\x7f');
    }
    {
        const auto c = read();
        REQUIRE(c);
        CHECK(c->dropped_tail);
        CHECK(c->boxes.empty());
        CHECK_FALSE(c->prepass);
    }
    // Another render's checkpoint (another fingerprint, box or channel count), or not a
    // checkpoint at all, is refused, naming the file.
    CHECK_THROWS_AS(read_checkpoint(path, 43, 5, 3), InputError);
    CHECK_THROWS_AS(read_checkpoint(path, 42, 6, 3), InputError);
    CHECK_THROWS_AS(read_checkpoint(path, 42, 5, 4), InputError);
    std::ofstream(path) << "not a checkpoint";
    try {
        read();
        FAIL("a file that is not a checkpoint was read");
    } catch (const InputError& e) {
        CHECK(std::string(e.what()).find(path.string()) != std::string::npos);
    }
    fs::remove(path);
    CHECK_FALSE(read());  // none: a render that starts afresh
}
