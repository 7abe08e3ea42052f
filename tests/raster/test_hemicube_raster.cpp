#include <doctest/doctest.h>

#include <numeric>
#include <set>

#include <tbb/parallel_for.h>

#include "raster/detail/triangle_batch.h"
#include "raster/visible_surface_processor.h"
#include "raster_test_util.h"

using namespace hcrt;
using namespace hcrt::test;

namespace {

Frame random_frame(Rng& rng) {
    Vec3 n;
    do {
        n = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    } while (glm::length(n) < 0.1 || glm::length(n) > 1.0);
    return rotate_about_normal(make_frame(glm::normalize(n)), rng.uniform(0, 2 * kPi));
}

}  // namespace

TEST_CASE("hemi-cube pixel directions: every one inside its own face, none on a seam") {
    for (int n : {8, 16, 32, 64}) {
        for (int f = 0; f < 5; ++f) {
            const int h = f == 0 ? n : n / 2;
            for (int j = 0; j < h; ++j) {
                for (int i = 0; i < n; ++i) {
                    const Vec3 d = hemicube_pixel_direction(f, n, i, j);
                    const Vec3 a = glm::abs(d);
                    CHECK(d.z > 0.0);
                    // The dominant axis decides the face; ties would be seams.
                    if (f == 0) {
                        CHECK(a.z > a.x);
                        CHECK(a.z > a.y);
                    } else if (f <= 2) {
                        CHECK(a.x > a.y);
                        CHECK(a.x > a.z);
                        CHECK((d.x > 0) == (f == 1));
                    } else {
                        CHECK(a.y > a.x);
                        CHECK(a.y > a.z);
                        CHECK((d.y > 0) == (f == 3));
                    }
                }
            }
        }
    }
}

TEST_CASE("a closed room seen from inside covers every pixel of every hemi-cube face") {
    const TriangleSoup room = closed_room(10.0, 7);
    const RasterScene rs = raster_scene(room);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    Rng rng(1);
    for (int trial = 0; trial < 200; ++trial) {
        const Vec3 p(rng.uniform(0.001, 9.999), rng.uniform(0.001, 9.999),
                     rng.uniform(0.001, 9.999));
        const int n = (trial % 3 == 0) ? 16 : (trial % 3 == 1 ? 32 : 64);
        rasterize(rs, make_hemicube_view(p, random_frame(rng), n, 1e-7), targets, scratch, stats);
        for (int f = 0; f < 5; ++f) {
            for (int y = 0; y < targets[f].height; ++y) {
                for (int x = 0; x < targets[f].width; ++x)
                    REQUIRE(targets[f].id_at(x, y) != kNoId);
            }
        }
    }
    // Some clusters lie whole inside one face and skip the outcode tests (in the 100k-triangle
    // benchmark room, 80% of them); many more are drawn packed, crossing face edges.
    CHECK(stats.clusters_inside > 0);
    CHECK(stats.cluster_faces_packed > stats.clusters_inside);
    // From a point 1e-6 off a wall (near plane 1e-9), geometry at the eye still works: the
    // wall's clusters next to the eye are not taken whole (W may fall below the near plane).
    for (int trial = 0; trial < 50; ++trial) {
        const Vec3 p(rng.uniform(0.1, 9.9), 1e-6, rng.uniform(0.1, 9.9));
        Frame up = rotate_about_normal(make_frame(Vec3(0, 1, 0)), rng.uniform(0, 2 * kPi));
        rasterize(rs, make_hemicube_view(p, up, 32, 1e-9), targets, scratch, stats);
        for (int f = 0; f < 5; ++f) {
            for (int y = 0; y < targets[f].height; ++y) {
                for (int x = 0; x < targets[f].width; ++x) {
                    const uint32_t id = targets[f].id_at(x, y);
                    REQUIRE(id != kNoId);
                    CHECK(decoded_id(id) != 0);  // the floor lies below the horizon
                }
            }
        }
    }
    CHECK(stats.triangles_clipped > 0);
}

TEST_CASE("rasterizer agrees with the Embree oracle on random scenes and placements") {
    Rng rng(2024);
    TriangleSoup soup = closed_room(10.0, 6);
    add_random_triangles(soup, 300, Vec3(1.0), Vec3(9.0), 1.2, 100, rng);
    const RasterScene rs = raster_scene(soup);
    const auto embree = make_embree_vsp(rs);
    const TileRasterizerVsp raster(rs);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget a[5], b[5];
    size_t pixels = 0, disagree = 0, unexplained = 0;
    for (int trial = 0; trial < 60; ++trial) {
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        const MultiView view = make_hemicube_view(p, random_frame(rng), trial % 2 ? 32 : 64, 1e-6);
        raster.render(view, a, scratch, stats);
        embree->render(view, b, scratch, stats);
        for (int f = 0; f < 5; ++f) {
            for (int y = 0; y < a[f].height; ++y) {
                for (int x = 0; x < a[f].width; ++x) {
                    ++pixels;
                    const uint32_t ia = a[f].id_at(x, y), ib = b[f].id_at(x, y);
                    if (ia == ib) continue;
                    ++disagree;
                    // Allowed: a depth tie, or a centre within snapping distance of an edge of
                    // one of the two triangles: then the two pixel neighbours disagree too.
                    const float za = a[f].depth_at(x, y), zb = b[f].depth_at(x, y);
                    const bool tie = std::abs(za - zb) <= 1e-4f * std::max(za, zb);
                    bool edge = false;
                    for (int dy = -1; dy <= 1 && !edge; ++dy) {
                        for (int dx = -1; dx <= 1 && !edge; ++dx) {
                            const int xx = x + dx, yy = y + dy;
                            if (xx < 0 || yy < 0 || xx >= a[f].width || yy >= a[f].height) continue;
                            const uint32_t n = a[f].id_at(xx, yy);
                            edge |= n != ia || b[f].id_at(xx, yy) != ib;
                        }
                    }
                    if (!tie && !edge) ++unexplained;
                }
            }
        }
    }
    MESSAGE("pixels ", pixels, ", disagreements ", disagree);
    // The n = 32 placements draw clusters packed that cross face edges (the n = 64 ones too).
    CHECK(stats.cluster_faces_packed > stats.clusters_inside);
    CHECK(double(disagree) / double(pixels) <= 1e-3);
    CHECK(unexplained == 0);
}

TEST_CASE("same buffers whatever the cluster batching or the thread count") {
    Rng rng(9);
    TriangleSoup soup = closed_room(10.0, 5);
    add_random_triangles(soup, 400, Vec3(1.0), Vec3(9.0), 1.0, 100, rng);
    // The same triangles in another order make other clusters.
    TriangleSoup shuffled = soup;
    std::vector<size_t> perm(soup.triangles.size());
    std::iota(perm.begin(), perm.end(), 0);
    for (size_t i = perm.size() - 1; i > 0; --i)
        std::swap(perm[i], perm[rng.next_u64() % (i + 1)]);
    for (size_t i = 0; i < perm.size(); ++i) {
        shuffled.triangles[i] = soup.triangles[perm[i]];
        shuffled.ids[i] = soup.ids[perm[i]];
    }
    const RasterScene ra = raster_scene(soup);
    const RasterScene rb = raster_scene(shuffled);
    CHECK(ra.clusters.size() > 4);
    std::vector<MultiView> views;
    for (int i = 0; i < 64; ++i) {
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        views.push_back(make_hemicube_view(p, random_frame(rng), 32, 1e-6));
    }
    auto render_all = [&](const RasterScene& rs, bool parallel) {
        std::vector<std::array<RasterTarget, 5>> out(views.size());
        auto one = [&](size_t i) {
            RasterScratch scratch;
            RasterStats stats;
            rasterize(rs, views[i], out[i], scratch, stats);
        };
        if (parallel) {
            tbb::parallel_for(size_t(0), views.size(), one);
        } else {
            for (size_t i = 0; i < views.size(); ++i)
                one(i);
        }
        return out;
    };
    const auto serial = render_all(ra, false);
    const auto threaded = render_all(ra, true);
    const auto reclustered = render_all(rb, true);
    for (size_t i = 0; i < views.size(); ++i) {
        for (int f = 0; f < 5; ++f) {
            REQUIRE(serial[i][f].id == threaded[i][f].id);
            REQUIRE(serial[i][f].depth == threaded[i][f].depth);
            REQUIRE(serial[i][f].id == reclustered[i][f].id);
            REQUIRE(serial[i][f].depth == reclustered[i][f].depth);
        }
    }
}

TEST_CASE("hierarchical culling skips clusters outside the hemi-cube") {
    // A point on the floor looking up: the clusters under the floor are never drawn.
    TriangleSoup soup = closed_room(10.0, 20);
    Rng rng(4);
    add_random_triangles(soup, 2000, Vec3(1, -20, 1), Vec3(9, -11, 9), 0.3, 100, rng);
    const RasterScene rs = raster_scene(soup);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    rasterize(rs, make_hemicube_view(Vec3(5, 1e-3, 5), make_frame(Vec3(0, 1, 0)), 32, 1e-6),
              targets, scratch, stats);
    // 2000 triangles under the floor and the floor's 800 lie below the horizon: only the
    // walls and ceiling (4000), give or take a shared cluster, are submitted.
    CHECK(stats.clusters_culled > 0);
    CHECK(stats.triangles_submitted < 4800);
}

TEST_CASE("regression: the batched and the general path snap a shared vertex identically") {
    // Vertices are projected for the batched path in SIMD (project_vertices) and for the
    // general path one at a time (snap); a vertex shared by triangles on different paths must
    // land on the same subpixel, or meshes crack. The two once computed X / W and X * (1 / W).
    Rng rng(12);
    const MultiView view = make_hemicube_view(Vec3(0.0), Frame{}, 64, 1e-6);
    std::vector<float> lx(4096), ly(4096), lz(4096);
    for (size_t i = 0; i < lx.size(); ++i) {
        lx[i] = static_cast<float>(rng.uniform(-3, 3));
        ly[i] = static_cast<float>(rng.uniform(-3, 3));
        lz[i] = static_cast<float>(rng.uniform(0.01, 3));
    }
    int compared = 0;
    for (int f = 0; f < 5; ++f) {
        const detail::FaceState fs = detail::make_face_state(view.faces[f]);
        detail::ProjectedVertices pv;
        // The face's rows, and an eye (a sum of two floats) off the origin: offsets are
        // then rounded too, as in a scene.
        const FaceView& face = view.faces[f];
        const detail::FaceRows rows{face.mx, face.my, face.mw};
        const Vec3f eye(0.25f, -0.5f, -0.125f), eye_lo(1e-8f, -2e-8f, 3e-9f);
        detail::project_vertices(lx.data(), ly.data(), lz.data(), static_cast<uint32_t>(lx.size()),
                                 rows, eye, eye_lo, fs, view.near, pv);
        for (size_t i = 0; i < lx.size(); ++i) {
            if (pv.code[i] & detail::kNotBatchable) {
                REQUIRE(pv.x[i] == 0);
                REQUIRE(pv.y[i] == 0);
                continue;
            }
            Vec3f h;
            detail::face_point(rows, eye, eye_lo, lx[i], ly[i], lz[i], h.x, h.y, h.z);
            const detail::SnappedVertex s = detail::snap(h);
            REQUIRE(s.x == pv.x[i]);
            REQUIRE(s.y == pv.y[i]);
            REQUIRE(s.z == pv.z[i]);
            ++compared;
        }
    }
    CHECK(compared > 5000);
}

TEST_CASE("packed projection: the unpacked subpixels, and a refusal outside the guard band") {
    // Packed vertices (x + g) | (y + g) << 16 must be the unpacked ones exactly, or a cluster
    // drawn packed in one face and unpacked in another cracks along the seam; and a vertex
    // outside the guard band (or behind the near plane) must make the projection refuse the
    // cluster, since its packed halves would wrap.
    Rng rng(77);
    const MultiView view = make_hemicube_view(Vec3(0.0), Frame{}, 32, 1e-6);
    const Vec3f eye(0.25f, -0.5f, -0.125f), eye_lo(1e-8f, -2e-8f, 3e-9f);
    int packed = 0, refused = 0;
    for (int f = 0; f < 5; ++f) {
        const FaceView& face = view.faces[f];
        detail::FaceState fs = detail::make_face_state(face);
        detail::set_packed_guard(fs);
        // 32 pixels of band each way for a 32-pixel face: the face and its band span 96.
        REQUIRE(fs.packed_guard == 32 * 256);
        const detail::FaceRows rows{face.mx, face.my, face.mw};
        for (int trial = 0; trial < 200; ++trial) {
            // 64 vertices around a random direction in the face: most clusters lie within
            // the band, some reach past it.
            const double u = rng.uniform(-1.5, 1.5), v = rng.uniform(-1.5, 1.5);
            const Vec3 dir = glm::normalize(Vec3(face.mx) * u + Vec3(face.my) * v + Vec3(face.mw));
            std::vector<float> px(64), py(64), pz(64);
            for (int i = 0; i < 64; ++i) {
                const Vec3 p =
                    dir * rng.uniform(0.5, 2.0) +
                    Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)) +
                    Vec3(eye);
                px[i] = static_cast<float>(p.x);
                py[i] = static_cast<float>(p.y);
                pz[i] = static_cast<float>(p.z);
            }
            detail::ProjectedVertices unpacked;
            detail::project_vertices(px.data(), py.data(), pz.data(), 64, rows, eye, eye_lo, fs,
                                     view.near, unpacked);
            std::vector<int32_t> xy(64);
            std::vector<float> z(64);
            uint32_t outside = 0;
            for (int i = 0; i < 64; i += detail::kLanes) {
                detail::vf vx, vy, vz, vzp;
                detail::vi vxy;
                std::memcpy(&vx, px.data() + i, sizeof vx);
                std::memcpy(&vy, py.data() + i, sizeof vy);
                std::memcpy(&vz, pz.data() + i, sizeof vz);
                outside |=
                    detail::project_packed(vx, vy, vz, rows, eye, eye_lo, fs, view.near, vxy, vzp);
                std::memcpy(xy.data() + i, &vxy, sizeof vxy);
                std::memcpy(z.data() + i, &vzp, sizeof vzp);
            }
            const bool ok = outside == 0;
            // Every vertex within the band, widened (outer) or narrowed (inner) by 0.01 pixel:
            // float rounding may decide a vertex on its edge either way.
            bool within_outer = true, within_inner = true;
            for (int i = 0; i < 64; ++i) {
                Vec3f h;
                detail::face_point(rows, eye, eye_lo, px[i], py[i], pz[i], h.x, h.y, h.z);
                for (const float band : {32.01f, 31.99f}) {
                    const bool in = h.z >= view.near && h.x / h.z >= -band &&
                                    h.x / h.z <= face.width + band && h.y / h.z >= -band &&
                                    h.y / h.z <= face.height + band;
                    (band > 32.0f ? within_outer : within_inner) &= in;
                }
            }
            if (!ok) {
                REQUIRE(!within_inner);  // refused only for a vertex outside the band
                ++refused;
                continue;
            }
            REQUIRE(within_outer);
            ++packed;
            for (int i = 0; i < 64; ++i) {
                REQUIRE((unpacked.code[i] & detail::kNotBatchable) == 0);
                REQUIRE((xy[i] & 0xffff) - fs.packed_guard == unpacked.x[i]);
                REQUIRE((xy[i] >> 16) - fs.packed_guard == unpacked.y[i]);
                REQUIRE(z[i] == unpacked.z[i]);
                REQUIRE((xy[i] & 0xffff) <= detail::kSmallExtent);
                REQUIRE((xy[i] >> 16) <= detail::kSmallExtent);
            }
        }
    }
    MESSAGE("packed ", packed, ", refused ", refused);
    CHECK(packed > 200);
    CHECK(refused > 50);
}

TEST_CASE("face culling in clustered views: the packed and unpacked paths keep the right faces") {
    // Random triangles of both orientations in a room: with culling, a pixel shows only faces
    // of the kept side, and where the nearest triangle without culling is of the kept side
    // the pixel is unchanged. The packed path computes the signed area from coordinates offset
    // by the guard band; its sign must come out as the unpacked path's.
    Rng rng(21);
    TriangleSoup soup = closed_room(10.0, 30);
    add_random_triangles(soup, 3000, Vec3(1.0), Vec3(9.0), 0.3, 1, rng);
    for (size_t i = 0; i < soup.ids.size(); ++i)
        soup.ids[i] = static_cast<uint32_t>(i);
    const RasterScene rs = raster_scene(soup);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget none[5], kept[5];
    size_t checked = 0;
    for (int trial = 0; trial < 30; ++trial) {
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        MultiView view = make_hemicube_view(p, random_frame(rng), 32, 1e-6);
        rasterize(rs, view, none, scratch, stats);
        for (CullMode mode : {CullMode::back, CullMode::front}) {
            view.cull = mode;
            rasterize(rs, view, kept, scratch, stats);
            const bool keep_back = mode == CullMode::front;
            for (int f = 0; f < 5; ++f) {
                for (int y = 0; y < kept[f].height; ++y) {
                    for (int x = 0; x < kept[f].width; ++x) {
                        const uint32_t k = kept[f].id_at(x, y), n = none[f].id_at(x, y);
                        if (k != kNoId) REQUIRE(seen_from_back(k) == keep_back);
                        if (n != kNoId && seen_from_back(n) == keep_back) {
                            REQUIRE(k == n);
                            ++checked;
                        }
                    }
                }
            }
        }
    }
    CHECK(checked > 30000);
    CHECK(stats.cluster_faces_packed > stats.clusters_inside);
    CHECK(stats.triangles_facing_culled > 0);
}

TEST_CASE("a scissored hemi-cube matches the full one inside the scissor") {
    // Clusters crossing a scissor edge are drawn packed with their boxes clamped to it (and,
    // crossing a face edge, into each face's guard band): what lands inside must be what the
    // full face has there, and nothing may land outside.
    Rng rng(5);
    TriangleSoup soup = closed_room(10.0, 40);
    add_random_triangles(soup, 2000, Vec3(1.0), Vec3(9.0), 0.3, 100, rng);
    for (size_t i = 0; i < soup.ids.size(); ++i)
        soup.ids[i] = static_cast<uint32_t>(i);  // every triangle its own ID
    const RasterScene rs = raster_scene(soup);
    RasterScratch scratch;
    RasterStats full_stats, cut_stats;
    RasterTarget full[5], cut[5];
    size_t compared = 0, exact = 0;
    for (int trial = 0; trial < 40; ++trial) {
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        MultiView view = make_hemicube_view(p, random_frame(rng), 32, 1e-6);
        rasterize(rs, view, full, scratch, full_stats);
        // One face scissored, so that the view keeps at most 16 distinct planes (9 + 4) and
        // takes the batched path; the others' scissors are the whole face.
        Scissor sc[5];
        for (int f = 0; f < 5; ++f)
            sc[f] = Scissor{0, 0, view.faces[f].width, view.faces[f].height};
        const int f = trial % 5;
        const int w = view.faces[f].width, h = view.faces[f].height;
        const int x0 = static_cast<int>(rng.uniform(0, w / 2));
        const int y0 = static_cast<int>(rng.uniform(0, h / 2));
        sc[f] = Scissor{x0, y0, x0 + 1 + static_cast<int>(rng.uniform(0, w - x0 - 1)),
                        y0 + 1 + static_cast<int>(rng.uniform(0, h - y0 - 1))};
        view.faces[f].scissor = sc[f];
        rasterize(rs, view, cut, scratch, cut_stats);
        for (int f = 0; f < 5; ++f) {
            for (int y = 0; y < full[f].height; ++y) {
                for (int x = 0; x < full[f].width; ++x) {
                    const bool in = x >= sc[f].x0 && x < sc[f].x1 && y >= sc[f].y0 && y < sc[f].y1;
                    if (!in) {
                        REQUIRE(cut[f].id_at(x, y) == kNoId);
                        continue;
                    }
                    REQUIRE(cut[f].id_at(x, y) == full[f].id_at(x, y));
                    // The same triangle; its depth may round differently, since a clamped
                    // box can send it to another kernel (each evaluates the same plane).
                    const float a = cut[f].depth_at(x, y), b = full[f].depth_at(x, y);
                    REQUIRE(std::abs(a - b) <= 1e-6f * b);
                    exact += a == b;
                    ++compared;
                }
            }
        }
    }
    // The scissored face's clusters are no longer inside it: packed with clamping.
    MESSAGE("packed ", cut_stats.cluster_faces_packed, " inside ", cut_stats.clusters_inside,
            " full: packed ", full_stats.cluster_faces_packed, " inside ",
            full_stats.clusters_inside, "; depths compared ", compared, ", exact ", exact);
    CHECK(cut_stats.cluster_faces_packed > cut_stats.clusters_inside + 1000);
}

TEST_CASE("a window target holds only its scissor's tiles and matches the full face there") {
    // Light-directed hemi-cubes rasterize windows of faces up to 4096 pixels across into
    // targets of the window's size (FaceView::scissor_storage).
    Rng rng(9);
    TriangleSoup soup = closed_room(10.0, 40);
    add_random_triangles(soup, 2000, Vec3(1.0), Vec3(9.0), 0.3, 100, rng);
    for (size_t i = 0; i < soup.ids.size(); ++i)
        soup.ids[i] = static_cast<uint32_t>(i);
    const RasterScene rs = raster_scene(soup);
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget full[5], cut[5];
    size_t compared = 0;
    for (int trial = 0; trial < 30; ++trial) {
        const int n = trial % 3 == 0 ? 32 : trial % 3 == 1 ? 200 : 1024;
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        const Frame frame = random_frame(rng);
        const int f = trial % 5;
        MultiView view = make_hemicube_view(p, frame, 2, 1e-6);
        view.face_count = 1;
        view.faces[0] = make_hemicube_face(f, n, n);
        const int w = view.faces[0].width, h = view.faces[0].height;
        const int x0 = static_cast<int>(rng.uniform(0, w - 1)),
                  y0 = static_cast<int>(rng.uniform(0, h - 1));
        const Scissor sc{x0, y0, std::min(w, x0 + 1 + static_cast<int>(rng.uniform(0, 70))),
                         std::min(h, y0 + 1 + static_cast<int>(rng.uniform(0, 70)))};
        view.faces[0].scissor = sc;
        rasterize(rs, view, full, scratch, stats);
        view.faces[0].scissor_storage = true;
        rasterize(rs, view, cut, scratch, stats);
        const int tiles_x = (sc.x1 - 1) / kTileSize - sc.x0 / kTileSize + 1;
        const int tiles_y = (sc.y1 - 1) / kTileSize - sc.y0 / kTileSize + 1;
        REQUIRE(cut[0].id.size() == size_t(tiles_x) * tiles_y * kTilePixels);
        for (int y = sc.y0; y < sc.y1; ++y) {
            for (int x = sc.x0; x < sc.x1; ++x) {
                REQUIRE(cut[0].id_at(x, y) == full[0].id_at(x, y));
                REQUIRE(cut[0].depth_at(x, y) == full[0].depth_at(x, y));
                compared += full[0].id_at(x, y) != kNoId;
            }
        }
    }
    CHECK(compared > 10000);
}

TEST_CASE("regression: triangles on the batched and the general path share vertices exactly") {
    // A grid of small triangles (batched path) with some huge ones (general path: over 64
    // pixels) and some crossing the near plane, all sharing vertices, in front of a camera-like
    // view. Each triangle is rasterized alone through the whole pipeline; every pixel centre
    // inside the mesh must be covered exactly once. The two paths once projected a vertex with
    // X / W and with X * (1 / W): shared vertices landed on different subpixels.
    Rng rng(31);
    for (int trial = 0; trial < 6; ++trial) {
        const int m = 24;
        std::vector<Vec3> grid((m + 1) * (m + 1));
        for (int j = 0; j <= m; ++j) {
            for (int i = 0; i <= m; ++i) {
                double x = -1.0 + 2.0 * i / m, y = -1.0 + 2.0 * j / m;
                if (i > 0 && i < m) x += rng.uniform(-0.3, 0.3) / m;
                if (j > 0 && j < m) y += rng.uniform(-0.3, 0.3) / m;
                grid[j * (m + 1) + i] = Vec3(x, y, 1.0 + 0.5 * x + rng.uniform(-0.01, 0.01));
            }
        }
        std::vector<std::array<Vec3, 3>> tris;
        for (int j = 0; j < m; ++j) {
            for (int i = 0; i < m; ++i) {
                const Vec3 a = grid[j * (m + 1) + i], b = grid[j * (m + 1) + i + 1];
                const Vec3 c = grid[(j + 1) * (m + 1) + i + 1], d = grid[(j + 1) * (m + 1) + i];
                tris.push_back({a, b, c});
                tris.push_back({a, c, d});
            }
        }
        // Around the grid: a frame of two huge triangles per side.
        const double big = 50.0;
        const Vec3 corner[4] = {grid[0], grid[m], grid[(m + 1) * (m + 1) - 1], grid[m * (m + 1)]};
        const Vec3 far[4] = {Vec3(-big, -big, 1 - 0.5 * big), Vec3(big, -big, 1 + 0.5 * big),
                             Vec3(big, big, 1 + 0.5 * big), Vec3(-big, big, 1 - 0.5 * big)};
        for (int k = 0; k < 4; ++k) {
            const int k1 = (k + 1) % 4;
            // The side of the grid from corner k to corner k1, walked vertex by vertex.
            std::vector<Vec3> side;
            for (int s = 0; s <= m; ++s) {
                int i = 0, j = 0;
                if (k == 0) i = s, j = 0;
                if (k == 1) i = m, j = s;
                if (k == 2) i = m - s, j = m;
                if (k == 3) i = 0, j = m - s;
                side.push_back(grid[j * (m + 1) + i]);
            }
            for (int s = 0; s < m; ++s)
                tris.push_back({side[s], far[k], side[s + 1]});
            tris.push_back({corner[k1], far[k], far[k1]});
        }
        const int n = 32;
        const MultiView view = make_hemicube_view(
            Vec3(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.0), Frame{}, n, 1e-6);
        std::vector<int> count(n * n, 0);
        RasterScratch scratch;
        RasterStats stats;
        RasterTarget targets[5];
        for (const auto& t : tris) {
            TriangleSoup one;
            one.add_triangle(t[0], t[1], t[2], 1);
            rasterize(raster_scene(one), view, targets, scratch, stats);
            for (int y = 0; y < n; ++y) {
                for (int x = 0; x < n; ++x)
                    count[y * n + x] += targets[0].id_at(x, y) != kNoId;
            }
        }
        CHECK(stats.triangles_clipped > 0);
        for (int p = 0; p < n * n; ++p)
            REQUIRE(count[p] == 1);
    }
}

TEST_CASE("regression: the eye keeps the precision of its double position") {
    // A wall at x = 64 and an eye 1.5e-6 in front of it, looking at it: in float the eye
    // rounds onto the wall (floats below 64 are 3.8e-6 apart), and only its low part puts the
    // wall in front of the near plane (1e-6). GCC 12 once folded the low part to 0 (raster's
    // through_float()), and the whole top face saw nothing.
    const std::vector<Vec3> positions = {{64, -64, -64}, {64, 64, -64}, {64, 64, 64}, {64, -64, 64},
                                         {-64, 0, 0},    {-64, 1, 0},   {-64, 0, 1}};
    const std::vector<std::array<uint32_t, 3>> triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}};
    const std::vector<uint32_t> ids = {7, 7, 9};
    const RasterScene rs = make_raster_scene(positions, triangles, ids);
    REQUIRE(rs.centre == Vec3(0.0));
    RasterScratch scratch;
    RasterStats stats;
    RasterTarget targets[5];
    const Vec3 eye(64.0 - 1.5e-6, 0.3, -0.2);
    REQUIRE(static_cast<float>(eye.x) == 64.0f);
    rasterize(rs, make_hemicube_view(eye, make_frame(Vec3(1, 0, 0)), 32, 1e-6), targets, scratch,
              stats);
    int wall = 0;
    for (uint32_t id : targets[0].id)
        wall += decoded_id(id) == 7;
    CHECK(wall == 32 * 32);
}

TEST_CASE("degenerate triangles on pixel centres draw nothing, in clusters inside one face") {
    // Collinear triangles lying along rows of top-face pixel centres, in front of a wall, in
    // clusters of their own that the view sees inside the top face (the path that sends
    // degenerate triangles on to setup): the buffers must be those of the wall alone.
    TriangleSoup wall;
    wall.add_grid(Vec3(-8, -8, 5), Vec3(16, 0, 0), Vec3(0, 16, 0), 40, 1);
    TriangleSoup both = wall;
    const int n = 32;
    for (int j = 8; j < 24; ++j) {
        const double y = -1.0 + (j + 0.5) * 2.0 / n;  // pixel centre row j at depth 1
        for (int k = 0; k < 4; ++k) {
            const double x0 = -0.5 + 0.25 * k;
            const uint32_t first = static_cast<uint32_t>(both.positions.size());
            both.positions.push_back(Vec3(x0, y, 1.0));
            both.positions.push_back(Vec3(x0 + 0.2, y, 1.0));
            both.positions.push_back(Vec3(x0 + 0.1, y, 1.0));
            both.triangles.push_back({first, first + 1, first + 2});
            both.ids.push_back(2);
        }
    }
    const MultiView view = make_hemicube_view(Vec3(0.0), Frame{}, n, 1e-6);
    RasterScratch scratch;
    RasterStats alone_stats, both_stats;
    RasterTarget alone[5], with_degenerate[5];
    rasterize(raster_scene(wall), view, alone, scratch, alone_stats);
    rasterize(raster_scene(both), view, with_degenerate, scratch, both_stats);
    CHECK(both_stats.clusters_inside > alone_stats.clusters_inside);
    CHECK(both_stats.triangles_setup >= alone_stats.triangles_setup + 64);  // they reached setup
    for (int f = 0; f < 5; ++f) {
        CHECK(with_degenerate[f].id == alone[f].id);
        CHECK(with_degenerate[f].depth == alone[f].depth);
    }
}

TEST_CASE("a subscene draws each of its triangles bit for bit as the whole scene does") {
    Rng rng(17);
    TriangleSoup soup = closed_room(10.0, 4);
    add_random_triangles(soup, 300, Vec3(1.0), Vec3(9.0), 1.5, 100, rng);
    const RasterScene whole = raster_scene(soup);
    // Every triangle, and those of every third ID (the subscene's clusters are runs of the
    // whole's).
    std::vector<uint32_t> all(whole.triangle_count()), some;
    std::iota(all.begin(), all.end(), 0u);
    for (uint32_t t = 0; t < whole.triangle_count(); ++t) {
        if (whole.id[t] % 3 == 0) some.push_back(t);
    }
    const RasterScene same = make_raster_subscene(whole, all);
    const RasterScene part = make_raster_subscene(whole, some);
    CHECK(same.triangle_count() == whole.triangle_count());
    CHECK(part.triangle_count() == some.size());
    CHECK(part.clusters.size() > 1);
    std::set<uint32_t> part_ids;
    for (uint32_t t : some)
        part_ids.insert(whole.id[t]);
    RasterScratch scratch;
    RasterStats stats;
    size_t compared = 0;
    for (int i = 0; i < 48; ++i) {
        const Vec3 p(rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5), rng.uniform(0.5, 9.5));
        // Hemi-cubes, and small windows (the packed path).
        MultiView view = make_hemicube_view(p, random_frame(rng), 32, 1e-6);
        if (i % 2 == 1) {
            view.face_count = 1;
            view.faces[0] = make_hemicube_face(0, 64, 64);
            view.faces[0].scissor = Scissor{16, 24, 40, 48};
            view.faces[0].scissor_storage = true;
        }
        std::array<RasterTarget, 5> a, b, c;
        rasterize(whole, view, a, scratch, stats);
        rasterize(same, view, b, scratch, stats);
        rasterize(part, view, c, scratch, stats);
        for (int f = 0; f < view.face_count; ++f) {
            REQUIRE(a[f].id == b[f].id);
            REQUIRE(a[f].depth == b[f].depth);
            // Where the whole scene shows one of the part's triangles, the part shows it too,
            // at the same depth; the part shows nothing else.
            for (size_t k = 0; k < a[f].id.size(); ++k) {
                REQUIRE((c[f].id[k] == kNoId || part_ids.count(decoded_id(c[f].id[k])) == 1));
                if (a[f].id[k] != kNoId && part_ids.count(decoded_id(a[f].id[k])) == 1) {
                    REQUIRE(c[f].id[k] == a[f].id[k]);
                    REQUIRE(c[f].depth[k] == a[f].depth[k]);
                    ++compared;
                }
            }
        }
    }
    CHECK(compared > 10000);
}
