// The box queue: boxes handed out in order within a window, bands and tiles delivered in
// order, and a streamed render equal to a whole one.

#include <doctest/doctest.h>

#include <thread>

#include "render/integrator.h"
#include "render/output/box_queue.h"
#include "render_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// Fills box i's kept pixels with a value only it gives, and reports it done.
void fill_and_finish(BoxQueue& queue, size_t i) {
    Image scratch;
    Image& target = queue.target(i, scratch);
    const PixelRect k = queue.kept(i);
    for (int y = k.y0; y < k.y1; ++y) {
        for (int x = k.x0; x < k.x1; ++x) {
            float* p = target.at(x - target.x, y - target.y);
            p[0] = float(x);
            p[1] = float(y);
            p[2] = float(i);
        }
    }
    queue.done(i, target);
}

}  // namespace

TEST_CASE("bands come out top to bottom, once each, and boxes wait for the window") {
    // A 50 x 40 crop from (5, 3) of a 60 x 50 frame, boxes of 16: 4 columns x 3 bands... the
    // crop's rows 3..43 touch box rows 0, 1 and 2.
    const PixelRect crop{5, 3, 55, 43};
    std::vector<Image> bands;
    BoxQueue queue(crop, 60, 50, 16, {"R", "G", "B"}, ImageDelivery::bands, 2,
                   [&](const Image& band) { bands.push_back(band); });
    REQUIRE(queue.size() == 4 * 3);
    CHECK(queue.kept(0).x0 == 5);
    CHECK(queue.kept(0).y0 == 3);
    CHECK(queue.kept(11).x1 == 55);
    CHECK(queue.kept(11).y1 == 43);

    // Two bands may be open: the third band's first box must wait.
    for (long i = 0; i < 8; ++i)
        REQUIRE(queue.take() == i);
    bool must_wait = false;
    CHECK(queue.try_take(must_wait) == -1);
    CHECK(must_wait);
    // Finishing the second band first delivers nothing: the first is not complete.
    for (size_t i = 4; i < 8; ++i)
        fill_and_finish(queue, i);
    CHECK(bands.empty());
    for (size_t i = 0; i < 3; ++i)
        fill_and_finish(queue, i);
    CHECK(bands.empty());
    CHECK(queue.try_take(must_wait) == -1);
    fill_and_finish(queue, 3);
    // Now both bands are out, in order, and the window has moved.
    REQUIRE(bands.size() == 2);
    CHECK(queue.try_take(must_wait) == 8);
    for (long i = 9; i < 12; ++i)
        REQUIRE(queue.take() == i);
    CHECK(queue.take() == -1);
    for (size_t i = 8; i < 12; ++i)
        fill_and_finish(queue, i);
    REQUIRE(bands.size() == 3);
    CHECK(queue.all_done());

    // Every pixel of the crop once, in its band, from the box that covers it.
    int row = crop.y0;
    for (const Image& band : bands) {
        CHECK(band.x == crop.x0);
        CHECK(band.y == row);
        CHECK(band.width == crop.x1 - crop.x0);
        CHECK(band.full_width == 60);
        for (int y = 0; y < band.height; ++y) {
            for (int x = 0; x < band.width; ++x) {
                const float* p = band.at(x, y);
                REQUIRE(p[0] == float(crop.x0 + x));
                REQUIRE(p[1] == float(row + y));
                REQUIRE(p[2] == float(((row + y) / 16) * 4 + (crop.x0 + x) / 16));
            }
        }
        row += band.height;
    }
    CHECK(row == crop.y1);
}

TEST_CASE("tiles come out in box order, however the boxes finish") {
    const PixelRect crop{0, 0, 40, 40};
    std::vector<Image> tiles;
    BoxQueue queue(crop, 40, 40, 16, {"R", "G", "B"}, ImageDelivery::tiles, 2,
                   [&](const Image& tile) { tiles.push_back(tile); });
    REQUIRE(queue.size() == 9);
    for (long i = 0; i < 6; ++i)
        REQUIRE(queue.take() == i);
    bool must_wait = false;
    CHECK(queue.try_take(must_wait) == -1);  // the window: two rows of boxes
    CHECK(must_wait);
    for (size_t i : {5, 3, 1, 4})
        fill_and_finish(queue, i);
    CHECK(tiles.empty());
    fill_and_finish(queue, 0);
    REQUIRE(tiles.size() == 2);  // 0 and 1; 2 is not done
    fill_and_finish(queue, 2);
    REQUIRE(tiles.size() == 6);
    for (long i = 6; i < 9; ++i) {
        REQUIRE(queue.take() == i);
        fill_and_finish(queue, size_t(i));
    }
    REQUIRE(tiles.size() == 9);
    for (size_t i = 0; i < tiles.size(); ++i) {
        CHECK(tiles[i].x == queue.kept(i).x0);
        CHECK(tiles[i].y == queue.kept(i).y0);
        CHECK(tiles[i].width == (i % 3 == 2 ? 8 : 16));
        CHECK(tiles[i].at(0, 0)[2] == float(i));
    }
}

TEST_CASE("stop() wakes a take() that waits for the window") {
    BoxQueue queue(PixelRect{0, 0, 32, 64}, 32, 64, 16, {"R", "G", "B"}, ImageDelivery::bands, 1,
                   [](const Image&) {});
    REQUIRE(queue.take() == 0);
    REQUIRE(queue.take() == 1);
    long got = 0;
    std::thread waiter([&] { got = queue.take(); });  // waits: band 1 is past the window
    queue.stop();
    waiter.join();
    CHECK(got == -1);
    CHECK(queue.stopped());
}

TEST_CASE("a streamed render, in bands or tiles, is the whole render's pixels") {
    const Scene scene = scene_from_json(
        R"({
      "camera": {"eye": [0, 2, -4], "look_at": [0, 0.5, 0], "fov": 60, "resolution": [37, 29]},
      "render": {"hemicube": 8, "box": 8, "orientation_jitter": true, "seed": 5},
      "materials": {"grey": {"diffuse": [0.6, 0.6, 0.6]}, "lamp": {"emission": [5, 5, 5]}},
      "objects": [)" +
        polygon_json("grey", {{-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}}) + "," +
        polygon_json("lamp", {{-0.5, 2, -0.5}, {0.5, 2, -0.5}, {0.5, 2, 0.5}, {-0.5, 2, 0.5}}) +
        R"(, {"type": "box", "material": "grey", "min": [-0.5, 0, -0.5], "max": [0.5, 0.8, 0.5]}]})");
    RenderOptions whole;
    whole.threads = 1;
    whole.aovs = true;
    whole.crop = PixelRect{3, 2, 35, 27};
    const Image reference = render_image(scene, whole).image;
    for (ImageDelivery delivery : {ImageDelivery::bands, ImageDelivery::tiles}) {
        for (int threads : {1, 3}) {
            CAPTURE(threads);
            Image assembled = make_image(reference.width, reference.height, reference.channels);
            int parts = 0, next_row = 2;
            RenderOptions streamed = whole;
            streamed.threads = threads;
            streamed.stream.delivery = delivery;
            streamed.stream.write = [&](const Image& part) {
                ++parts;
                if (delivery == ImageDelivery::bands) {
                    CHECK(part.y == next_row);  // in order
                    next_row += part.height;
                }
                for (int y = 0; y < part.height; ++y) {
                    for (int x = 0; x < part.width; ++x) {
                        std::copy_n(part.at(x, y), part.channel_count(),
                                    assembled.at(part.x - 3 + x, part.y - 2 + y));
                    }
                }
            };
            const RenderResult r = render_image(scene, streamed);
            CHECK(r.image.pixels.empty());
            CHECK(parts == (delivery == ImageDelivery::bands ? 4 : 4 * 5));
            CHECK(assembled.pixels == reference.pixels);
        }
    }
}

TEST_CASE("a stream that fails to write stops the render, which throws and does not hang") {
    // One column of boxes, so that the other threads soon wait for the first band to be
    // written: the failure must wake them.
    const Scene scene = scene_from_json(
        R"({
      "camera": {"eye": [0, 2, -4], "look_at": [0, 0.5, 0], "fov": 60, "resolution": [8, 96]},
      "render": {"hemicube": 8, "box": 8},
      "materials": {"grey": {"diffuse": [0.6, 0.6, 0.6]}, "lamp": {"emission": [5, 5, 5]}},
      "objects": [)" +
        polygon_json("grey", {{-3, 0, -3}, {-3, 0, 3}, {3, 0, 3}, {3, 0, -3}}) + "," +
        polygon_json("lamp", {{-0.5, 2, -0.5}, {0.5, 2, -0.5}, {0.5, 2, 0.5}, {-0.5, 2, 0.5}}) +
        "]}");
    for (ImageDelivery delivery : {ImageDelivery::bands, ImageDelivery::tiles}) {
        RenderOptions options;
        options.threads = 3;
        options.stream.delivery = delivery;
        int parts = 0;
        options.stream.write = [&](const Image&) {
            if (++parts == 1) throw std::runtime_error("disk full");
        };
        CHECK_THROWS_WITH_AS(render_image(scene, options), "disk full", std::runtime_error);
        CHECK(parts == 1);
    }
}
