#include <doctest/doctest.h>

#include <algorithm>
#include <limits>
#include <numeric>

#include "raster/rasterizer.h"
#include "raster_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

// A plain 2-D face: pixel position equals (X, Y) when W = 1.
FaceView plain_face(int w, int h) {
    FaceView f;
    f.mx = {1, 0, 0};
    f.my = {0, 1, 0};
    f.mw = {0, 0, 1};
    f.width = w;
    f.height = h;
    return f;
}

HomogeneousTriangle tri2d(Vec2 a, Vec2 b, Vec2 c, uint32_t id, float w = 1.0f) {
    HomogeneousTriangle t;
    t.v[0] = Vec3f(float(a.x) * w, float(a.y) * w, w);
    t.v[1] = Vec3f(float(b.x) * w, float(b.y) * w, w);
    t.v[2] = Vec3f(float(c.x) * w, float(c.y) * w, w);
    t.id = id;
    return t;
}

// How many of `tris` cover each pixel centre, each rasterized alone.
std::vector<int> coverage_counts(const std::vector<HomogeneousTriangle>& tris, int w, int h) {
    std::vector<int> count(size_t(w) * h, 0);
    const FaceView face = plain_face(w, h);
    RasterTarget target;
    RasterStats stats;
    for (const auto& t : tris) {
        resize_target(target, w, h);
        rasterize_triangles(std::span(&t, 1), face, 1e-6f, CullMode::none, target, stats);
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x)
                count[size_t(y) * w + x] += target.id_at(x, y) != kNoId;
        }
    }
    return count;
}

// A square face of `size` pixels looking along +z, 90 degrees across: pixel (size / 2) (1 + x / z,
// 1 + y / z) sees local direction (x, y, z).
FaceView centred_face(int size) {
    const float c = 0.5f * static_cast<float>(size);
    FaceView face;
    face.mx = {c, 0, c};
    face.my = {0, c, c};
    face.mw = {0, 0, 1};
    face.width = face.height = size;
    return face;
}

// A local point in a face's homogeneous coordinates (X, Y, W).
Vec3f to_face(const FaceView& face, Vec3f l) {
    return Vec3f(glm::dot(face.mx, l), glm::dot(face.my, l), glm::dot(face.mw, l));
}

// Snap to the rasterizer's 1/256 grid so the oracle sees the same triangle.
Vec2 snap(Vec2 p) {
    return glm::round(p * 256.0) / 256.0;
}

}  // namespace

TEST_CASE("random fans cover every interior pixel centre exactly once") {
    Rng rng(42);
    for (int trial = 0; trial < 20; ++trial) {
        const int w = 64, h = 48;
        const Vec2 centre = snap(Vec2(rng.uniform(20, 44), rng.uniform(16, 32)));
        const int n = rng.uniform_int(3, 24);
        std::vector<Vec2> ring(n);
        for (int k = 0; k < n; ++k) {
            const double angle = 2 * kPi * (k + rng.uniform(0.1, 0.9)) / n;
            ring[k] =
                snap(centre + rng.uniform(3.0, 18.0) * Vec2(std::cos(angle), std::sin(angle)));
        }
        std::vector<HomogeneousTriangle> tris;
        for (int k = 0; k < n; ++k)
            tris.push_back(tri2d(centre, ring[k], ring[(k + 1) % n], k));
        const std::vector<int> count = coverage_counts(tris, w, h);
        int covered = 0;
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                const int c = count[size_t(y) * w + x];
                REQUIRE(c <= 1);
                covered += c;
                // Strictly inside one fan triangle, or strictly inside the star across a
                // spoke: must be covered.
                const Vec2 p(x + 0.5, y + 0.5);
                double best = -1.0;
                for (int k = 0; k < n; ++k) {
                    best = std::max(best, inside_margin(centre, ring[k], ring[(k + 1) % n], p));
                }
                const bool on_spoke = [&] {
                    for (int k = 0; k < n; ++k) {
                        const Vec2 d = ring[k] - centre, q = p - centre;
                        const double cross = d.x * q.y - d.y * q.x;
                        const double along = glm::dot(d, q) / glm::dot(d, d);
                        if (std::abs(cross) < 1e-9 && along > 0 && along < 1) return true;
                    }
                    return false;
                }();
                if (best > 1e-9 || on_spoke) CHECK(c == 1);
                if (best < -1e-9 && !on_spoke) {
                    // Outside every triangle by more than rounding: never covered, unless on
                    // the spoke of a neighbour (handled above).
                    bool outside_all = true;
                    for (int k = 0; k < n; ++k) {
                        outside_all &= inside_margin(centre, ring[k], ring[(k + 1) % n], p) < -1e-9;
                    }
                    if (outside_all) CHECK(c == 0);
                }
            }
        }
        // Coverage matches the star's area within its perimeter (each boundary pixel at most).
        double area = 0.0, perimeter = 0.0;
        for (int k = 0; k < n; ++k) {
            const Vec2 a = ring[k] - centre, b = ring[(k + 1) % n] - centre;
            area += 0.5 * (a.x * b.y - a.y * b.x);
            perimeter += glm::length(ring[(k + 1) % n] - ring[k]);
        }
        CHECK(std::abs(covered - std::abs(area)) <= perimeter + 4);
    }
}

TEST_CASE("perturbed grids are watertight with random sub-pixel offsets") {
    Rng rng(7);
    for (int trial = 0; trial < 10; ++trial) {
        const int w = 80, h = 80, m = rng.uniform_int(3, 12);
        const double cell = 60.0 / m;
        const Vec2 origin(10 + rng.uniform(), 10 + rng.uniform());
        std::vector<Vec2> grid((m + 1) * (m + 1));
        for (int j = 0; j <= m; ++j) {
            for (int i = 0; i <= m; ++i) {
                Vec2 p = origin + Vec2(i, j) * cell;
                // Interior vertices wander; boundary vertices stay on the square.
                // Small enough that no cell folds over (checked below).
                if (i > 0 && i < m) p.x += rng.uniform(-0.2, 0.2) * cell;
                if (j > 0 && j < m) p.y += rng.uniform(-0.2, 0.2) * cell;
                grid[j * (m + 1) + i] = snap(p);
            }
        }
        std::vector<HomogeneousTriangle> tris;
        for (int j = 0; j < m; ++j) {
            for (int i = 0; i < m; ++i) {
                const Vec2 a = grid[j * (m + 1) + i], b = grid[j * (m + 1) + i + 1];
                const Vec2 c = grid[(j + 1) * (m + 1) + i + 1], d = grid[(j + 1) * (m + 1) + i];
                auto cross = [](Vec2 o, Vec2 p, Vec2 q) {
                    return (p.x - o.x) * (q.y - o.y) - (p.y - o.y) * (q.x - o.x);
                };
                REQUIRE(cross(a, b, c) > 0);
                REQUIRE(cross(b, c, d) > 0);
                REQUIRE(cross(c, d, a) > 0);
                REQUIRE(cross(d, a, b) > 0);
                // Mixed windings: the fill rule must not care.
                if ((i + j) % 2) {
                    tris.push_back(tri2d(a, b, c, 1));
                    tris.push_back(tri2d(a, d, c, 2));
                } else {
                    tris.push_back(tri2d(a, b, d, 1));
                    tris.push_back(tri2d(b, c, d, 2));
                }
            }
        }
        const std::vector<int> count = coverage_counts(tris, w, h);
        const Vec2 lo = grid.front(), hi = grid.back();
        int covered = 0;
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                const double px = x + 0.5, py = y + 0.5;
                const int c = count[size_t(y) * w + x];
                covered += c;
                REQUIRE(c <= 1);
                if (px > lo.x && px < hi.x && py > lo.y && py < hi.y) REQUIRE(c == 1);
                if (px < lo.x || px > hi.x || py < lo.y || py > hi.y) REQUIRE(c == 0);
            }
        }
        const double area = (hi.x - lo.x) * (hi.y - lo.y);
        CHECK(std::abs(covered - area) <= 2 * ((hi.x - lo.x) + (hi.y - lo.y)) + 4);
    }
}

TEST_CASE("fill rule: edges and vertices through pixel centres") {
    SUBCASE("a vertical edge through a column of centres goes to exactly one side") {
        const auto count = coverage_counts(
            {tri2d({4.5, 0}, {4.5, 8}, {0, 8}, 1), tri2d({4.5, 0}, {9, 0}, {4.5, 8}, 2)}, 16, 8);
        for (int y = 0; y < 8; ++y)
            CHECK(count[y * 16 + 4] == 1);
    }
    SUBCASE("a horizontal edge through a row of centres goes to exactly one side") {
        const auto count = coverage_counts(
            {tri2d({0, 3.5}, {16, 3.5}, {8, 0}, 1), tri2d({0, 3.5}, {8, 8}, {16, 3.5}, 2)}, 16, 8);
        for (int x = 1; x < 15; ++x)
            CHECK(count[3 * 16 + x] == 1);
    }
    SUBCASE("a vertex on a centre shared by a full fan is covered once") {
        const Vec2 c(8.5, 8.5);
        std::vector<HomogeneousTriangle> fan;
        const Vec2 ring[6] = {{14.5, 8.5}, {11.5, 14.5}, {5.5, 14.5},
                              {2.5, 8.5},  {5.5, 2.5},   {11.5, 2.5}};
        for (int k = 0; k < 6; ++k)
            fan.push_back(tri2d(c, ring[k], ring[(k + 1) % 6], k));
        const auto count = coverage_counts(fan, 16, 16);
        CHECK(count[8 * 16 + 8] == 1);
        for (int k = 0; k < 6; ++k) {
            const int x = int(ring[k].x), y = int(ring[k].y);
            CHECK(count[y * 16 + x] <= 1);
        }
    }
    SUBCASE("a diagonal shared edge through centres") {
        const auto count = coverage_counts({tri2d({0.5, 0.5}, {12.5, 12.5}, {0.5, 12.5}, 1),
                                            tri2d({0.5, 0.5}, {12.5, 0.5}, {12.5, 12.5}, 2)},
                                           16, 16);
        for (int k = 1; k < 12; ++k)
            CHECK(count[k * 16 + k] == 1);
    }
}

TEST_CASE("tiny, sliver, degenerate and huge triangles") {
    RasterStats stats;
    // Degenerate: all three vertices collinear.
    auto c1 = coverage_counts({tri2d({1, 1}, {5, 5}, {9, 9}, 1)}, 16, 16);
    CHECK(std::accumulate(c1.begin(), c1.end(), 0) == 0);
    // Tiny triangle around a centre covers exactly it; one between centres covers nothing.
    auto c2 = coverage_counts({tri2d({3.4, 3.4}, {3.7, 3.4}, {3.5, 3.7}, 1)}, 8, 8);
    CHECK(c2[3 * 8 + 3] == 1);
    CHECK(std::accumulate(c2.begin(), c2.end(), 0) == 1);
    auto c3 = coverage_counts({tri2d({3.6, 3.6}, {3.9, 3.6}, {3.8, 3.9}, 1)}, 8, 8);
    CHECK(std::accumulate(c3.begin(), c3.end(), 0) == 0);
    // A sliver along a row of centres, 1/256 pixel thick.
    auto c4 = coverage_counts(
        {tri2d({0.0, 2.5 - 1.0 / 256}, {16.0, 2.5}, {0.0, 2.5 + 1.0 / 256}, 1)}, 16, 8);
    int row = 0;
    for (int x = 0; x < 16; ++x)
        row += c4[2 * 16 + x];
    CHECK(row >= 1);
    CHECK(row <= 16);
    CHECK(std::accumulate(c4.begin(), c4.end(), 0) == row);
    // Huge: vertices thousands of pixels out (guard band and 64-bit path) cover everything.
    auto c5 = coverage_counts({tri2d({-9000, -9000}, {9000, -9000}, {0, 9000}, 1)}, 32, 24);
    CHECK(std::accumulate(c5.begin(), c5.end(), 0) == 32 * 24);
    // Beyond the guard band: clipped, still covering everything and nothing twice.
    auto c6 = coverage_counts({tri2d({-1e6, -1e6}, {1e6, -1e6}, {16, 1e6}, 1)}, 32, 24);
    CHECK(std::accumulate(c6.begin(), c6.end(), 0) == 32 * 24);
}

TEST_CASE("near plane: a triangle through the eye plane is clipped, never wrapped") {
    // A floor y = -1 below an eye looking along +z (W = z): it spans from behind the eye to far
    // ahead. Only pixels below the horizon (v > centre) may be covered, and all of those are.
    const int w = 32, h = 32;
    // (v grows with y here; the floor is at y = +1, below in pixel space.)
    const FaceView face = centred_face(w);
    auto hom = [&](Vec3f l) { return to_face(face, l); };
    HomogeneousTriangle a, b;
    a.v[0] = hom({-100, 1, -50});
    a.v[1] = hom({100, 1, -50});
    a.v[2] = hom({100, 1, 200});
    b.v[0] = hom({-100, 1, -50});
    b.v[1] = hom({100, 1, 200});
    b.v[2] = hom({-100, 1, 200});
    a.id = b.id = 3;
    RasterTarget target;
    resize_target(target, w, h);
    RasterStats stats;
    const HomogeneousTriangle both[2] = {a, b};
    rasterize_triangles(both, face, 1e-4f, CullMode::none, target, stats);
    CHECK(stats.triangles_clipped == 2);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            // Pixel centre direction (dx, dy, 1) with dy = (y + 0.5 - 16) / 16 hits y = 1 at
            // z = 1/dy in front when dy > 0, within x in [-100, 100] and z <= 200.
            const double dy = (y + 0.5 - 16) / 16.0, dx = (x + 0.5 - 16) / 16.0;
            const bool expected = dy > 0 && 1.0 / dy <= 200.0 && std::abs(dx / dy) <= 100.0;
            CHECK((target.id_at(x, y) != kNoId) == expected);
            if (expected) CHECK(target.depth_at(x, y) == doctest::Approx(dy).epsilon(1e-4));
        }
    }
    // Entirely behind the eye: nothing.
    HomogeneousTriangle behind;
    behind.v[0] = hom({-1, 1, -5});
    behind.v[1] = hom({1, 1, -5});
    behind.v[2] = hom({0, -1, -1});
    RasterTarget t2;
    resize_target(t2, w, h);
    rasterize_triangles(std::span(&behind, 1), face, 1e-4f, CullMode::none, t2, stats);
    CHECK(std::count(t2.id.begin(), t2.id.end(), kNoId) == long(t2.id.size()));
}

TEST_CASE("depth test keeps the nearest and breaks exact ties by the smaller ID") {
    const FaceView face = plain_face(16, 16);
    RasterTarget target;
    RasterStats stats;
    const HomogeneousTriangle near_t = tri2d({0, 0}, {16, 0}, {0, 16}, 9, 1.0f);
    const HomogeneousTriangle far_t = tri2d({0, 0}, {16, 0}, {0, 16}, 2, 2.0f);
    const HomogeneousTriangle tie = tri2d({0, 0}, {16, 0}, {0, 16}, 5, 1.0f);
    std::vector<HomogeneousTriangle> order = {far_t, near_t, tie};
    LineVector<uint32_t> first;
    for (int perm = 0; perm < 6; ++perm) {
        resize_target(target, 16, 16);
        rasterize_triangles(order, face, 1e-6f, CullMode::none, target, stats);
        CHECK(decoded_id(target.id_at(2, 2)) == 5);
        CHECK(target.depth_at(2, 2) == doctest::Approx(1.0));
        if (first.empty()) first = target.id;
        CHECK(target.id == first);
        std::next_permutation(order.begin(), order.end(),
                              [](const auto& x, const auto& y) { return x.id < y.id; });
    }
}

TEST_CASE("face culling is a per-call choice and the back flag is stored") {
    const FaceView face = plain_face(8, 8);
    // Counter-clockwise in pixel space (positive area) is the back face.
    const HomogeneousTriangle back_t = tri2d({0, 0}, {8, 0}, {0, 8}, 4);
    const HomogeneousTriangle front_t = tri2d({0, 0}, {0, 8}, {8, 0}, 4);
    RasterStats stats;
    for (CullMode mode : {CullMode::none, CullMode::back, CullMode::front}) {
        RasterTarget a, b;
        resize_target(a, 8, 8);
        resize_target(b, 8, 8);
        rasterize_triangles(std::span(&back_t, 1), face, 1e-6f, mode, a, stats);
        rasterize_triangles(std::span(&front_t, 1), face, 1e-6f, mode, b, stats);
        const uint32_t ia = a.id_at(1, 1), ib = b.id_at(1, 1);
        CHECK((ia != kNoId) == (mode != CullMode::back));
        CHECK((ib != kNoId) == (mode != CullMode::front));
        if (ia != kNoId) CHECK(seen_from_back(ia));
        if (ib != kNoId) CHECK_FALSE(seen_from_back(ib));
        if (ia != kNoId) CHECK(decoded_id(ia) == 4);
    }
}

TEST_CASE("a scissor limits writes to its rectangle") {
    FaceView face = plain_face(32, 32);
    face.scissor = Scissor{5, 9, 20, 13};
    const HomogeneousTriangle t = tri2d({-100, -100}, {100, -100}, {0, 100}, 1);
    RasterTarget target;
    resize_target(target, 32, 32);
    RasterStats stats;
    rasterize_triangles(std::span(&t, 1), face, 1e-6f, CullMode::none, target, stats);
    for (int y = 0; y < 32; ++y) {
        for (int x = 0; x < 32; ++x) {
            const bool in = x >= 5 && x < 20 && y >= 9 && y < 13;
            CHECK((target.id_at(x, y) != kNoId) == in);
        }
    }
    CHECK(stats.pixels_written == 15 * 4);
}

TEST_CASE("regression: clipping to a tiny near plane wrapped an edge-on wall across the face") {
    // A wall 1e-5 to the right of the eye, from below the eye's horizon up: seen nearly
    // edge-on it covers the whole right half of the top face. Clipping it to W >= 1e-12 in
    // float lost W to cancellation; the wall came out mirrored onto the left half.
    const FaceView face = centred_face(64);
    auto hom = [&](Vec3f l) { return to_face(face, l); };
    const Vec3f a(1e-5f, 2.1f, -6.4e-6f), b(1e-5f, 2.1f, 3.0f), c(1e-5f, -1.9f, 3.0f),
        d(1e-5f, -1.9f, -6.4e-6f);
    HomogeneousTriangle t[2];
    t[0].v[0] = hom(a);
    t[0].v[1] = hom(b);
    t[0].v[2] = hom(c);
    t[1].v[0] = hom(a);
    t[1].v[1] = hom(c);
    t[1].v[2] = hom(d);
    RasterTarget target;
    resize_target(target, 64, 64);
    RasterStats stats;
    rasterize_triangles(t, face, 1e-12f, CullMode::none, target, stats);
    for (int y = 0; y < 64; ++y) {
        for (int x = 0; x < 64; ++x)
            CHECK((target.id_at(x, y) != kNoId) == (x >= 32));
    }
}

TEST_CASE("a large triangle beside a narrow view is dropped before clipping, not when it enters") {
    // A narrow view (scissor 8 x 8 pixels about the axis) ending at far_cull W = 10, and walls
    // x = const reaching from behind the eye to far ahead: they straddle the view's planes, so
    // the outcodes keep them, and only the wall that meets the pyramid may write pixels.
    FaceView face = centred_face(32);
    face.scissor = Scissor{12, 12, 20, 20};
    face.far_cull = 10.0f;
    auto hom = [&](Vec3f l) { return to_face(face, l); };
    auto wall = [&](float x, uint32_t id) {
        HomogeneousTriangle t;
        t.v[0] = hom({x, -5, -5});
        t.v[1] = hom({x, 5, -5});
        t.v[2] = hom({x, 0, 50});
        t.id = id;
        return t;
    };
    auto drawn = [&](const HomogeneousTriangle& t, RasterStats& stats) {
        RasterTarget target;
        resize_target(target, 32, 32);
        rasterize_triangles(std::span(&t, 1), face, 1e-4f, CullMode::none, target, stats);
        return 32 * 32 - std::count(target.id.begin(), target.id.end(), kNoId);
    };
    // x = 3: the pixel centres' rays (|x / z| <= 3.5 / 16) meet it only beyond W = 13.7.
    RasterStats beside;
    CHECK(drawn(wall(3.0f, 1), beside) == 0);
    CHECK(beside.triangles_clipped == 1);
    CHECK(beside.triangles_empty == 1);
    CHECK(beside.triangles_setup == 0);
    // Without far_cull the same wall is drawn where those rays meet it.
    face.far_cull = std::numeric_limits<float>::infinity();
    RasterStats unbounded;
    CHECK(drawn(wall(3.0f, 1), unbounded) > 0);
    // x = 1 meets the pyramid from W = 4.6 on: drawn, far_cull or not.
    face.far_cull = 10.0f;
    RasterStats crossing;
    CHECK(drawn(wall(1.0f, 2), crossing) > 0);
    CHECK(crossing.triangles_setup >= 1);
}
