#include "render/direct/light_directed.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <span>

#include "core/check.h"
#include "core/form_factor.h"
#include "raster/rasterizer.h"
#include "raster/simd.h"
#include "render/direct/shaft_cache.h"

namespace hcrt {
namespace {

// Keeps the part of convex polygon `in` where side(v) >= 0 (Sutherland-Hodgman), into `out`;
// side() is linear, so an edge that crosses meets the boundary at fa / (fa - fb) of its length.
template <typename Point, typename Side>
void clip_convex(std::span<const Point> in, Side&& side, std::vector<Point>& out) {
    out.clear();
    const size_t count = in.size();
    for (size_t i = 0; i < count; ++i) {
        const Point& a = in[i];
        const Point& b = in[(i + 1) % count];
        const double fa = side(a), fb = side(b);
        if (fa >= 0.0) out.push_back(a);
        if ((fa >= 0.0) != (fb >= 0.0)) out.push_back(a + (fa / (fa - fb)) * (b - a));
    }
}

// The part of `in` where dot(plane, v) >= 0.
void clip_polygon(std::span<const Vec3> in, const Vec3& plane, std::vector<Vec3>& out) {
    clip_convex(
        in, [&](const Vec3& v) { return glm::dot(plane, v); }, out);
}

// The part of `in` where s * (p[axis] - bound) >= 0.
void clip_outline(std::span<const Vec2> in, int axis, double bound, double s,
                  std::vector<Vec2>& out) {
    clip_convex(
        in, [&](const Vec2& v) { return s * (v[axis] - bound); }, out);
}

// The unit face's map from local directions to (X, Y, W) (raster/view.h), and its inverse:
// the direction through face position (u, v) is inverse * (u, v, 1).
struct UnitFace {
    Vec3 mx, my, mw;
    Mat3 inverse;
};

const UnitFace& unit_face(int f) {
    static const std::array<UnitFace, kHemicubeFaces> faces = [] {
        std::array<UnitFace, kHemicubeFaces> out;
        for (int k = 0; k < kHemicubeFaces; ++k) {
            const FaceView v = make_hemicube_face(k, 2, 2);
            out[k].mx = Vec3(v.mx);
            out[k].my = Vec3(v.my);
            out[k].mw = Vec3(v.mw);
            out[k].inverse = glm::inverse(glm::transpose(Mat3(out[k].mx, out[k].my, out[k].mw)));
        }
        return out;
    }();
    return faces[f];
}

// How far a pixel that straddles an emitter's outline looks for pixels inside it.
constexpr int kVoteRadius = 4;

// Whether emitter e gets a window at `eye`: the caller has not summed it itself, and the eye
// sees its emitting side (see emitter_side_seen()).
bool wants_window(const Scene& scene, const EmitterTable& emitters, const LightDirectedState& state,
                  uint32_t e, const Vec3& eye, uint32_t& stored, double& distance) {
    return (state.skip.empty() || !state.skip[e]) &&
           emitter_side_seen(scene, emitters, e, eye, stored, distance);
}

int round_up_even(double x) {
    const double c = std::ceil(0.5 * std::min(x, 1e9));
    return 2 * static_cast<int>(std::max(c, 1.0));
}

// Windows on the hemi-cube's faces (sampled outline): see the header.
void find_face_windows(const Scene& scene, const EmitterTable& emitters,
                       const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                       LightDirectedState& state, std::vector<EmitterWindow>& out) {
    const int n = params.hemicube.n;
    const double k = params.k;
    for (uint32_t e = 0; e < emitters.count(); ++e) {
        const int poly = static_cast<int>(emitters.polygon_of[e]);
        const Polygon& pg = scene.polygons[poly];
        uint32_t stored;
        double distance;
        if (!wants_window(scene, emitters, state, e, eye, stored, distance)) continue;
        state.polygon.clear();
        for (int i = 0; i < pg.vertex_count; ++i)
            state.polygon.push_back(frame.to_local(scene.polygon_vertex(poly, i) - eye));
        for (int f = 0; f < kHemicubeFaces; ++f) {
            // The face at two pixels across: u = X / W in [0, 2] is a + 1, v = Y / W is b + 1
            // (top) or b (sides). Clip to the face's pyramid: 0 <= X <= 2 W, 0 <= Y <= h W.
            const UnitFace& unit = unit_face(f);
            const Vec3 &mx = unit.mx, &my = unit.my, &mw = unit.mw;
            const double h = f == 0 ? 2.0 : 1.0;
            std::vector<Vec3>& a = state.clipped;
            std::vector<Vec3>& b = state.clipped2;
            clip_polygon(state.polygon, mx, a);
            clip_polygon(a, 2.0 * mw - mx, b);
            clip_polygon(b, my, a);
            clip_polygon(a, h * mw - my, b);
            if (b.size() < 3) continue;
            // Bounding box and area of the projection; a vertex at the eye (W = 0) may spread
            // it over the whole face.
            double u0 = 2.0, u1 = 0.0, v0 = h, v1 = 0.0, area = 0.0;
            bool unbounded = false;
            Vec2 first(0.0), previous(0.0);
            for (size_t i = 0; i < b.size(); ++i) {
                const double w = glm::dot(mw, b[i]);
                if (!(w > 0.0)) {
                    unbounded = true;
                    break;
                }
                const Vec2 q(glm::dot(mx, b[i]) / w, glm::dot(my, b[i]) / w);
                u0 = std::min(u0, q.x);
                u1 = std::max(u1, q.x);
                v0 = std::min(v0, q.y);
                v1 = std::max(v1, q.y);
                if (i == 0) {
                    first = q;
                } else {
                    area += previous.x * q.y - q.x * previous.y;
                }
                previous = q;
            }
            area = std::abs(0.5 * (area + previous.x * first.y - first.x * previous.y));
            if (unbounded) {
                u0 = 0.0;
                u1 = 2.0;
                v0 = 0.0;
                v1 = h;
                area = 2.0 * h;
            }
            u0 = std::clamp(u0, 0.0, 2.0);
            u1 = std::clamp(u1, 0.0, 2.0);
            v0 = std::clamp(v0, 0.0, h);
            v1 = std::clamp(v1, 0.0, h);
            const double eu = u1 - u0, ev = v1 - v0;
            if (!(eu > 0.0) || !(ev > 0.0) || !(area > 0.0)) continue;
            // Pixels shaped like the box, so that the projection covers about k x k of them;
            // then at most max_window_pixels over the box.
            const double fill = std::min(area / (eu * ev), 1.0);
            double scale = std::sqrt(fill) / std::max(k, 1.0);  // pixel side over box side
            const double pixels = 1.0 / (scale * scale);
            const double cap = params.max_window_pixels;
            if (pixels > cap) scale *= std::sqrt(pixels / cap);
            EmitterWindow win;
            win.face = f;
            win.emitter = e;
            win.stored = stored;
            win.nx =
                k > 0 ? std::clamp(round_up_even(2.0 / (eu * scale)), n, kMaxWindowResolution) : n;
            win.ny =
                k > 0 ? std::clamp(round_up_even(2.0 / (ev * scale)), n, kMaxWindowResolution) : n;
            const int width = win.nx, height = f == 0 ? win.ny : win.ny / 2;
            // One pixel of margin: the rasterizer sees the emitter in float.
            auto lo = [](double x, int cells, int limit) {
                return std::clamp(static_cast<int>(std::floor(x * 0.5 * cells)) - 1, 0, limit);
            };
            auto hi = [](double x, int cells, int limit) {
                return std::clamp(static_cast<int>(std::ceil(x * 0.5 * cells)) + 1, 0, limit);
            };
            win.x0 = lo(u0, win.nx, width);
            win.x1 = hi(u1, win.nx, width);
            win.y0 = lo(v0, win.ny, height);
            win.y1 = hi(v1, win.ny, height);
            if (win.x1 <= win.x0 || win.y1 <= win.y0) continue;
            win.view = make_hemicube_face(f, win.nx, win.ny);
            win.view.scissor = Scissor{win.x0, win.y0, win.x1, win.y1};
            win.view.scissor_storage = true;
            out.push_back(win);
        }
    }
}

// Windows on the emitters' planes (exact outline): see the header.
void find_plane_windows(const Scene& scene, const EmitterTable& emitters,
                        const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                        double jitter, LightDirectedState& state, std::vector<EmitterWindow>& out) {
    const double k = std::max(params.k, 1);
    // The grid's offset, a fraction of a pixel each way, and its turn, from the hemi-cube's
    // turn's random number (uniform in [0, 1), so are these).
    const double offset_s = jitter * 4096.0 - std::floor(jitter * 4096.0);
    const double offset_t = jitter * 16777216.0 - std::floor(jitter * 16777216.0);
    for (uint32_t e = 0; e < emitters.count(); ++e) {
        const int poly = static_cast<int>(emitters.polygon_of[e]);
        const Polygon& pg = scene.polygons[poly];
        uint32_t stored;
        double distance;
        if (!wants_window(scene, emitters, state, e, eye, stored, distance)) continue;
        // The plane's normal towards the eye, and the grid's axes along the longest edge.
        const Vec3 towards = frame.to_local(distance > 0.0 ? pg.normal : -pg.normal);
        const double d = std::abs(distance);
        state.polygon.clear();
        double longest = -1.0;
        Vec3 along(0.0);
        for (int i = 0; i < pg.vertex_count; ++i) {
            state.polygon.push_back(frame.to_local(scene.polygon_vertex(poly, i) - eye));
            if (i > 0) {
                const Vec3 edge = state.polygon[i] - state.polygon[i - 1];
                if (glm::dot(edge, edge) > longest) {
                    longest = glm::dot(edge, edge);
                    along = edge;
                }
            }
        }
        // The part above the point's tangent plane.
        clip_polygon(state.polygon, Vec3(0, 0, 1), state.clipped);
        const bool cut = std::any_of(state.polygon.begin(), state.polygon.end(),
                                     [](const Vec3& q) { return q.z < 0.0; });
        if (state.clipped.size() < 3) continue;
        const Vec3 es0 = glm::normalize(along - glm::dot(along, towards) * towards);
        const Vec3 et0 = glm::cross(es0, towards);
        // A long thin emitter turns less: its box widens by about its length times the turn's
        // sine, so the turn is held to twice the angle its width subtends along its length
        // (the box then widens by at most about twice the emitter's width).
        double along_lo = kInfinity, along_hi = -kInfinity, across_lo = kInfinity,
               across_hi = -kInfinity;
        for (const Vec3& q : state.clipped) {
            along_lo = std::min(along_lo, glm::dot(es0, q));
            along_hi = std::max(along_hi, glm::dot(es0, q));
            across_lo = std::min(across_lo, glm::dot(et0, q));
            across_hi = std::max(across_hi, glm::dot(et0, q));
        }
        // (Where the width reaches tan(kMaxGridTurn / 2) of the length, with a margin far above
        // rounding, the arc tangent would give at least kMaxGridTurn: it is not taken.)
        const double width = across_hi - across_lo, length = along_hi - along_lo;
        const double max_turn = width >= kTanHalfMaxGridTurn * (1.0 + 1e-9) * length
                                    ? kMaxGridTurn
                                    : std::min(kMaxGridTurn, 2.0 * std::atan2(width, length));
        const double turn = max_turn * (2.0 * jitter - 1.0);
        const Vec3 es = std::cos(turn) * es0 + std::sin(turn) * et0;
        const Vec3 et = glm::cross(es, towards);  // es x et is the viewing direction, -towards
        double s0 = kInfinity, s1 = -kInfinity, t0 = kInfinity, t1 = -kInfinity, area = 0.0;
        for (size_t i = 0; i < state.clipped.size(); ++i) {
            const Vec3& q = state.clipped[i];
            const Vec3& r = state.clipped[(i + 1) % state.clipped.size()];
            s0 = std::min(s0, glm::dot(es, q));
            s1 = std::max(s1, glm::dot(es, q));
            t0 = std::min(t0, glm::dot(et, q));
            t1 = std::max(t1, glm::dot(et, q));
            area += glm::dot(es, q) * glm::dot(et, r) - glm::dot(es, r) * glm::dot(et, q);
        }
        area = 0.5 * std::abs(area);
        if (!(s1 > s0) || !(t1 > t0) || !(area > 0.0)) continue;
        // Square pixels, k x k of them over the emitter's area, at most max_window_pixels
        // over its box (each way at least one and at most kMaxWindowResolution).
        double cell = std::sqrt(area) / k;
        const double box = (s1 - s0) * (t1 - t0) / (cell * cell);
        if (box > params.max_window_pixels) cell *= std::sqrt(box / params.max_window_pixels);
        const double cs = std::max(cell, (s1 - s0) / kMaxWindowResolution);
        const double ct = std::max(cell, (t1 - t0) / kMaxWindowResolution);
        s0 -= offset_s * cs;
        t0 -= offset_t * ct;
        EmitterWindow win;
        win.emitter = e;
        win.stored = stored;
        win.x1 = std::max(static_cast<int>(std::ceil((s1 - s0) / cs)), 1);
        win.y1 = std::max(static_cast<int>(std::ceil((t1 - t0) / ct)), 1);
        // The grid's corner on the plane, and its pixel steps.
        win.corner = -d * towards + s0 * es + t0 * et;
        win.step_s = cs * es;
        win.step_t = ct * et;
        win.plane_distance = d;
        win.hide_distance =
            std::max(d / (1.0 + kPlaneMargin) - kPlaneSlack * scene.bounds.diagonal(), 0.0);
        // W is the distance along -towards (d on the plane); a point l on the plane is at
        // grid position (es . (l - corner) / cs, et . (l - corner) / ct), and a point off it
        // where the ray from the eye meets the plane: X = (es d - (es . corner) g) . l / cs,
        // with W = g . l, g = -towards.
        const Vec3 g = -towards;
        win.view.mx = Vec3f((d * es - glm::dot(es, win.corner) * g) / cs);
        win.view.my = Vec3f((d * et - glm::dot(et, win.corner) * g) / ct);
        win.view.mw = Vec3f(g);
        win.view.width = win.x1;
        win.view.height = win.y1;
        // Only what lies nearer than the plane can hide the emitter (see sum_plane_window()):
        // not the emitter itself, nor a ceiling it is set into.
        win.view.far_cull = static_cast<float>(win.hide_distance);
        // Nor what lies below the tangent plane, where the outline has no part.
        win.view.keep = Vec3f(0, 0, 1);
        win.form_factor = std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), state.clipped));
        win.first_vertex = static_cast<int>(state.outline.size());
        for (const Vec3& q : state.clipped)
            state.outline.emplace_back(glm::dot(es, q - win.corner) / cs,
                                       glm::dot(et, q - win.corner) / ct);
        win.vertex_count = static_cast<int>(state.clipped.size());
        win.cut = cut;
        out.push_back(win);
    }
}

// A wholly seen plane window's light: its exact form factor times the intensity. Not inlined,
// so that the product is rounded alike wherever it is taken, not fused into a sum there.
[[gnu::noinline]] Rgb unoccluded_light(const EmitterWindow& w, const EmitterTable& emitters) {
    return w.form_factor * emitters.intensity[w.stored];
}

// Whether any pixel of the target sees a surface nearer than `plane` (a depth 1 / W; its
// padding holds 0). Depths are 0 or positive, so their bits compare as integers (a reduction
// the compiler vectorizes).
bool any_nearer(const RasterTarget& target, float plane) {
    const float* depth = target.depth.data();
    const size_t n = target.depth.size();
    int32_t nearest = 0;
    for (size_t i = 0; i < n; ++i)
        nearest = std::max(nearest, std::bit_cast<int32_t>(depth[i]));
    return nearest > std::bit_cast<int32_t>(plane);
}

// Bits [x0, x1) of row `r`.
void set_bits(uint64_t* r, int x0, int x1) {
    while (x0 < x1) {
        const int b = x0 & 63, n = std::min(64 - b, x1 - x0);
        r[x0 >> 6] |= (n == 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1) << b;
        x0 += n;
    }
}

// Sizes the masks for window w and sets the pixels that see an occluder: a surface other than
// the emitter (`back`, its back side's stored ID) nearer than `plane`.
void mark_occluded(const EmitterWindow& w, const RasterTarget& target, uint32_t back, float plane,
                   WindowMasks& m) {
    m.width = w.x1 - w.x0;
    m.height = w.y1 - w.y0;
    m.words = (m.width + 63) / 64;
    const size_t total = static_cast<size_t>(m.words) * m.height;
    m.occluded.assign(total, 0);
    m.inside.assign(total, 0);
    m.band.assign(total, 0);
    m.hidden.resize(total);
    m.band_lo.assign(m.height, m.width);
    m.band_hi.assign(m.height, -1);
    // A tile's row of pixels at a time: plane windows start on a tile's corner (x0 = 0), so a
    // tile's row is eight stored pixels in a row, and eight bits of one word.
    const uint32_t* const ids = target.id.data();
    const float* const depths = target.depth.data();
    for (int y = 0; y < m.height; ++y) {
        uint64_t* row = m.occluded.data() + static_cast<size_t>(y) * m.words;
        for (int x = 0; x < m.width; x += kTileSize) {
            const size_t base = target.index(w.x0 + x, w.y0 + y);
            const uint32_t bits =
                simd::occluder_row_bits(ids + base, depths + base, back, kNoId, plane);
            const int count = std::min(kTileSize, m.width - x);
            row[x >> 6] |= static_cast<uint64_t>(bits & ((1u << count) - 1)) << (x & 63);
        }
    }
}

// Sets the pixels whose centres lie inside the outline, and those within its extent across
// their row's band.
void mark_outline(std::span<const Vec2> outline, WindowMasks& m) {
    const int width = m.width, height = m.height, words = m.words;
    int* const band_lo = m.band_lo.data();
    int* const band_hi = m.band_hi.data();
    auto extend_band = [&](int row, double x) {
        if (row < 0 || row >= height) return;
        band_lo[row] = std::min(band_lo[row], static_cast<int>(std::floor(x)));
        band_hi[row] = std::max(band_hi[row], static_cast<int>(std::ceil(x)));
    };
    m.crossings.clear();
    for (size_t i = 0; i < outline.size(); ++i) {
        const Vec2& a = outline[i];
        const Vec2& b = outline[(i + 1) % outline.size()];
        extend_band(static_cast<int>(std::floor(a.y)), a.x);
        if (a.y == b.y) continue;
        const double y0 = std::min(a.y, b.y), y1 = std::max(a.y, b.y);
        auto x_at = [&](double v) { return a.x + (v - a.y) / (b.y - a.y) * (b.x - a.x); };
        // Integer lines: the bands on both sides.
        for (int j = std::max(0, static_cast<int>(std::ceil(y0)));
             j <= std::min(height, static_cast<int>(std::floor(y1))); ++j) {
            const double x = x_at(j);
            extend_band(j - 1, x);
            extend_band(j, x);
        }
        // Centre lines v = r + 0.5 in [y0, y1).
        for (int r = std::max(0, static_cast<int>(std::ceil(y0 - 0.5))); r < height && r + 0.5 < y1;
             ++r) {
            m.crossings.push_back({r, x_at(r + 0.5)});
        }
    }
    // Sorted by row (counting), then along each row (a few each: insertion).
    std::vector<int>& first = m.row_first;
    first.assign(height + 1, 0);
    for (const WindowMasks::Crossing& c : m.crossings)
        ++first[c.row + 1];
    for (int r = 0; r < height; ++r)
        first[r + 1] += first[r];
    m.sorted.resize(m.crossings.size());
    for (const WindowMasks::Crossing& c : m.crossings)
        m.sorted[first[c.row]++] = c;
    for (size_t i = 1; i < m.sorted.size(); ++i) {
        const WindowMasks::Crossing c = m.sorted[i];
        size_t j = i;
        for (; j > 0 && m.sorted[j - 1].row == c.row && m.sorted[j - 1].x > c.x; --j)
            m.sorted[j] = m.sorted[j - 1];
        m.sorted[j] = c;
    }
    const std::vector<WindowMasks::Crossing>& crossings = m.sorted;
    for (size_t i = 0; i + 1 < crossings.size(); i += 2) {
        const WindowMasks::Crossing& c0 = crossings[i];
        const WindowMasks::Crossing& c1 = crossings[i + 1];
        if (c0.row != c1.row) {  // (rounding at a vertex: resynchronize)
            --i;
            continue;
        }
        // Centres x + 0.5 in [c0, c1).
        const int x0 = std::max(0, static_cast<int>(std::ceil(c0.x - 0.5)));
        const int x1 = std::min(width, static_cast<int>(std::ceil(c1.x - 0.5)));
        set_bits(m.inside.data() + static_cast<size_t>(c0.row) * words, x0, x1);
    }
    for (int y = 0; y < height; ++y)
        set_bits(m.band.data() + static_cast<size_t>(y) * words, std::max(m.band_lo[y], 0),
                 std::min(m.band_hi[y], width));
}

// Two of a window's masks, for reading pixel by pixel.
struct MaskPixels {
    const uint64_t* inside;
    const uint64_t* occluded;
    int width, height, words;
    // Pixel (x, y)'s bit in mask a (false outside the window).
    bool at(const uint64_t* a, int x, int y) const {
        return x >= 0 && y >= 0 && x < width && y < height &&
               ((a[static_cast<size_t>(y) * words + (x >> 6)] >> (x & 63)) & 1u) != 0;
    }
};

// How many of pixel (x, y)'s nearest neighbours inside the outline vote (4-neighbours, else
// diagonal ones, else the rings out to kVoteRadius pixels), and whether any sees an occluder.
std::pair<int, bool> vote(const MaskPixels& m, int x, int y) {
    int voters = 0, votes = 0;
    for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
        if (m.at(m.inside, x + dx, y + dy)) {
            ++voters;
            votes += m.at(m.occluded, x + dx, y + dy);
        }
    }
    if (voters == 0) {
        for (const auto& [dx, dy] : {std::pair{1, 1}, {-1, 1}, {1, -1}, {-1, -1}}) {
            if (m.at(m.inside, x + dx, y + dy)) {
                ++voters;
                votes += m.at(m.occluded, x + dx, y + dy);
            }
        }
    }
    for (int r = 2; r <= kVoteRadius && voters == 0; ++r) {
        for (int dy = -r; dy <= r; ++dy) {
            for (int dx = -r; dx <= r; ++dx) {
                if ((std::abs(dx) == r || std::abs(dy) == r) && m.at(m.inside, x + dx, y + dy)) {
                    ++voters;
                    votes += m.at(m.occluded, x + dx, y + dy);
                }
            }
        }
    }
    return {voters, votes > 0};
}

struct RunCounts {
    size_t hidden = 0, visible = 0;
};

// Sets the hidden pixels: those whose centres see an occluder through the emitter. One whose
// centre lies outside the outline (it straddles the outline) says nothing about the emitter's
// part of it: a wall the emitter is set against is nearer than its plane there. It takes the
// word of its nearest neighbours whose centres lie inside (vote()), and its own only when it
// has none; but where its centre looks below the tangent plane (the plane cuts the emitter)
// its own is not defined (FaceView::keep), and with no neighbours to vote it is not hidden.
// Returns the runs along rows of hidden and of visible pixels.
RunCounts mark_hidden(const EmitterWindow& w, WindowMasks& m) {
    const int width = m.width, height = m.height, words = m.words;
    const uint64_t last_word = width % 64 == 0 ? ~uint64_t{0} : (uint64_t{1} << (width % 64)) - 1;
    // (Local pointers: the compiler cannot tell these vectors' data from each other's.)
    const uint64_t* const occluded = m.occluded.data();
    const uint64_t* const inside = m.inside.data();
    const uint64_t* const band = m.band.data();
    uint64_t* const hidden = m.hidden.data();
    // Whether pixel (x, y)'s centre lies below the tangent plane (its local z below the eye's),
    // or within a sixteenth of a pixel above it, closer than rasterization can tell sides apart
    // (vertices snap to 1/256 pixel).
    const double rise_s = w.step_s.z, rise_t = w.step_t.z;
    const double rise0 = w.corner.z + 0.5 * (rise_s + rise_t);
    const double rounding = (std::abs(rise_s) + std::abs(rise_t)) / 16.0;
    auto below = [&](int x, int y) { return rise0 + x * rise_s + y * rise_t < rounding; };
    const MaskPixels pixels{inside, occluded, width, height, words};
    RunCounts runs;
    for (int y = 0; y < height; ++y) {
        uint64_t hidden_before = 0, visible_before = 0;  // the bit before each word's first
        for (int k = 0; k < words; ++k) {
            const size_t i = static_cast<size_t>(y) * words + k;
            uint64_t h = occluded[i] & inside[i];
            uint64_t straddling = ~inside[i] & band[i] & (w.cut ? ~uint64_t{0} : occluded[i]);
            if (straddling != 0 && !w.cut) {
                // Those with a 4-neighbour inside, a word at a time: hidden where one of those
                // is occluded (what vote() finds first).
                auto bits = [&](int yy, int kk, bool only_occluded) {
                    if (yy < 0 || yy >= height || kk < 0 || kk >= words) return uint64_t{0};
                    const size_t j = static_cast<size_t>(yy) * words + kk;
                    return only_occluded ? inside[j] & occluded[j] : inside[j];
                };
                auto neighbours = [&](bool only_occluded) {
                    return (bits(y, k, only_occluded) << 1) |
                           (bits(y, k - 1, only_occluded) >> 63) |
                           (bits(y, k, only_occluded) >> 1) |
                           (bits(y, k + 1, only_occluded) << 63) | bits(y - 1, k, only_occluded) |
                           bits(y + 1, k, only_occluded);
                };
                const uint64_t voted = straddling & neighbours(false);
                h |= voted & neighbours(true);
                straddling &= ~voted;
            }
            for (uint64_t b = straddling; b != 0; b &= b - 1)
                [[unlikely]] {
                    const int x = k * 64 + std::countr_zero(b);
                    const bool own = (occluded[i] & b & -b) != 0;
                    if (w.cut && below(x, y)) {
                        const auto [voters, hides] = vote(pixels, x, y);
                        if (voters > 0 && hides) h |= b & -b;
                    } else if (own) {
                        const auto [voters, hides] = vote(pixels, x, y);
                        if (voters == 0 || hides) h |= b & -b;
                    }
                }
            hidden[i] = h;
            const uint64_t v = ~h & (k + 1 == words ? last_word : ~uint64_t{0});
            runs.hidden += static_cast<size_t>(std::popcount(h & ~((h << 1) | hidden_before)));
            runs.visible += static_cast<size_t>(std::popcount(v & ~((v << 1) | visible_before)));
            hidden_before = h >> 63;
            visible_before = v >> 63;
        }
    }
    return runs;
}

// The form factor of the part of the outline under the hidden pixels (`counted`) or under the
// others. Runs of counted pixels along each row; a run with the same ends as one in the row
// above extends it into a block, so that each block is clipped once. Pixels beyond the row's
// band hold none of the outline: a run that reaches past the band's end extends to the
// window's edge there (so that more runs share their ends), and one beyond it is dropped.
double counted_form_factor(const EmitterWindow& w, std::span<const Vec2> outline,
                           const WindowMasks& m, bool counted, WindowBlocks& scratch) {
    const int width = m.width, height = m.height, words = m.words;
    double summed = 0.0;
    // The form factor of the part of the outline under pixels [s, e) x [y0, y1). (A side on
    // the window's edge clips nothing: the outline lies inside the window.)
    auto under = [&](const OccludedBlock& b, int y1) {
        std::span<const Vec2> piece = outline;
        std::vector<Vec2>* into = &scratch.piece;
        auto clip = [&](int axis, int bound, double s) {
            clip_outline(piece, axis, bound, s, *into);
            piece = *into;
            into = into == &scratch.piece ? &scratch.piece2 : &scratch.piece;
        };
        if (b.s > w.x0) clip(0, b.s, 1.0);
        if (b.e < w.x1) clip(0, b.e, -1.0);
        if (b.y0 > w.y0) clip(1, b.y0, 1.0);
        if (y1 < w.y1) clip(1, y1, -1.0);
        if (piece.size() < 3) return;
        scratch.lifted.clear();
        for (const Vec2& q : piece)
            scratch.lifted.push_back(w.corner + q.x * w.step_s + q.y * w.step_t);
        summed += std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), scratch.lifted));
    };
    // The row's first pixel at or after x whose bit is `want` (width: none).
    auto next_counted = [&](const uint64_t* r, int x, bool want) {
        for (int k = x >> 6; k < words; ++k) {
            uint64_t bits = want ? r[k] : ~r[k];
            if (k == x >> 6) bits &= ~uint64_t{0} << (x & 63);
            if (bits != 0) return std::min(k * 64 + std::countr_zero(bits), width);
        }
        return width;
    };
    std::vector<OccludedBlock>& open = scratch.open;
    std::vector<OccludedBlock>& next = scratch.next;
    open.clear();
    for (int y = 0; y <= height; ++y) {
        next.clear();
        if (y < height) {
            const uint64_t* row = m.hidden.data() + static_cast<size_t>(y) * words;
            const int band_begin = std::max(m.band_lo[y], 0);
            const int band_end = std::min(m.band_hi[y], width);
            for (int x = next_counted(row, 0, counted); x < band_end;) {
                const int e = next_counted(row, x, !counted);
                if (e > band_begin)
                    next.push_back({(x <= band_begin ? 0 : x) + w.x0,
                                    (e >= band_end ? width : e) + w.x0, y + w.y0});
                x = e < width ? next_counted(row, e, counted) : width;
            }
        }
        // Match this row's runs with the blocks above (both sorted by s).
        size_t i = 0, j = 0;
        while (i < open.size()) {
            while (j < next.size() && next[j].s < open[i].s)
                ++j;
            if (j < next.size() && next[j].s == open[i].s && next[j].e == open[i].e) {
                next[j].y0 = open[i].y0;
                ++j;
            } else {
                under(open[i], y + w.y0);
            }
            ++i;
        }
        std::swap(open, next);
    }
    return summed;
}

// The exact outline's sum over a plane window (see the header): its pixels that see occluders,
// which of them hide the emitter, and the exact form factor of the outline's visible part.
Rgb sum_plane_window(const EmitterWindow& w, const RasterTarget& target,
                     const EmitterTable& emitters, LightDirectedState& state) {
    const uint32_t back = (w.stored & ~1u) + 1;
    const std::span<const Vec2> outline(state.outline.data() + w.first_vertex,
                                        static_cast<size_t>(w.vertex_count));
    // Occluded: the pixel sees a surface nearer than the hide distance (depth 1 / W larger than
    // its reciprocal; none where it is 0). Most windows have no occluded pixel: one pass over
    // the whole target's depths says so.
    const float plane = w.hide_distance > 0.0 ? 1.0f / static_cast<float>(w.hide_distance)
                                              : std::numeric_limits<float>::infinity();
    if (!any_nearer(target, plane)) return unoccluded_light(w, emitters);
    WindowMasks& masks = state.masks;
    mark_occluded(w, target, back, plane, masks);
    mark_outline(outline, masks);
    const RunCounts runs = mark_hidden(w, masks);
    if (runs.hidden == 0) return unoccluded_light(w, emitters);
    // The pixels of the band partition the outline (those beyond it hold none of it), so the
    // emitter's visible form factor is its exact one less that of its part under the hidden
    // pixels, or the sum of that of its part under the others: whichever takes fewer runs
    // along rows. Both are exact up to rounding, and in umbra the second is exactly zero.
    const bool counted = runs.hidden <= runs.visible;
    const double summed = counted_form_factor(w, outline, masks, counted, state.blocks);
    const double visible = counted ? w.form_factor - summed : summed;
    return (visible > 1e-12 * w.form_factor ? visible : 0.0) * emitters.intensity[w.stored];
}

}  // namespace

bool emitter_side_seen(const Scene& scene, const EmitterTable& emitters, uint32_t e,
                       const Vec3& eye, uint32_t& stored, double& distance) {
    const Polygon& pg = scene.polygons[emitters.polygon_of[e]];
    distance = glm::dot(pg.normal, eye) - pg.offset;
    stored = 2 * e + (distance > 0.0 ? 0 : 1);
    return distance != 0.0 && emitters.intensity[stored] != Rgb(0.0);
}

void find_emitter_windows(const Scene& scene, const EmitterTable& emitters,
                          const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                          double jitter, LightDirectedState& state,
                          std::vector<EmitterWindow>& out) {
    if (params.exact_outline) {
        find_plane_windows(scene, emitters, params, eye, frame, jitter, state, out);
    } else {
        find_face_windows(scene, emitters, params, eye, frame, state, out);
    }
}

Rgb sum_window(const EmitterWindow& w, const RasterTarget& target, const EmitterTable& emitters,
               LightDirectedState& state) {
    if (w.face < 0) return sum_plane_window(w, target, emitters, state);
    const bool top = w.face == 0;
    const int cols = w.x1 - w.x0 + 1, rows = w.y1 - w.y0 + 1;
    // The window's grid lines: a = -1 + 2 i / nx; b = -1 + 2 j / ny (top) or 2 j / ny.
    state.lines.a.resize(cols);
    state.lines.qa.resize(cols);
    state.lines.b.resize(rows);
    state.lines.qb.resize(rows);
    for (int i = 0; i < cols; ++i) {
        const double a = -1.0 + 2.0 * (w.x0 + i) / w.nx;
        state.lines.a[i] = a;
        state.lines.qa[i] = 1.0 / std::sqrt(1.0 + a * a);
    }
    for (int j = 0; j < rows; ++j) {
        const double b = (top ? -1.0 : 0.0) + 2.0 * (w.y0 + j) / w.ny;
        state.lines.b[j] = b;
        state.lines.qb[j] = 1.0 / std::sqrt(1.0 + b * b);
    }
    // A run of pixels [s, e) (window-relative columns) of row j, times 2 pi: the corner terms
    // of rectangle_form_factor(), paired so that each pair of arc tangents along one grid line
    // is one, atan(x) - atan(y) = atan((x - y) / (1 + x y)) (here |x y| < 1), which also keeps
    // the small differences of neighbouring lines exact to rounding.
    const double* la = state.lines.a.data();
    const double* qa = state.lines.qa.data();
    const double* lb = state.lines.b.data();
    const double* qb = state.lines.qb.data();
    auto datan = [](double x, double y) { return std::atan((x - y) / (1.0 + x * y)); };
    auto run_value = [&](int s, int e, int j) {
        if (top) {
            const double b0 = lb[j], b1 = lb[j + 1];
            return la[e] * qa[e] * datan(b1 * qa[e], b0 * qa[e]) -
                   la[s] * qa[s] * datan(b1 * qa[s], b0 * qa[s]) +
                   b1 * qb[j + 1] * datan(la[e] * qb[j + 1], la[s] * qb[j + 1]) -
                   b0 * qb[j] * datan(la[e] * qb[j], la[s] * qb[j]);
        }
        return qb[j] * datan(la[e] * qb[j], la[s] * qb[j]) -
               qb[j + 1] * datan(la[e] * qb[j + 1], la[s] * qb[j + 1]);
    };
    const uint32_t front = 2 * w.emitter, back = front + 1;
    double sum_front = 0.0, sum_back = 0.0;
    for (int y = w.y0; y < w.y1; ++y) {
        const int j = y - w.y0;
        int x = w.x0;
        while (x < w.x1) {
            const uint32_t stored = target.id_at(x, y);
            if (stored != front && stored != back) {
                ++x;
                continue;
            }
            const int s = x;
            while (x < w.x1 && target.id_at(x, y) == stored)
                ++x;
            (stored == front ? sum_front : sum_back) += run_value(s - w.x0, x - w.x0, j);
        }
    }
    const double scale = 1.0 / (2.0 * kPi);
    return (scale * sum_front) * emitters.intensity[front] +
           (scale * sum_back) * emitters.intensity[back];
}

Rgb light_directed_gather(const Scene& scene, const VisibleSurfaceProcessor& vsp,
                          const EmitterTable& emitters, const LightDirectedParams& params,
                          const Vec3& p, const Vec3& n, double angle, LightDirectedState& state,
                          RasterScratch& scratch, RasterStats& stats, LightDirectedCounts& counts,
                          const ShaftCache* shafts, ShaftLookup* lookup) {
    if (emitters.empty()) return Rgb(0.0);
    const Frame frame = rotate_about_normal(make_frame(n), angle);
    const Vec3 eye = p + params.hemicube.offset * n;
    state.windows.clear();
    state.outline.clear();
    find_emitter_windows(scene, emitters, params, eye, frame, angle / (2.0 * kPi), state,
                         state.windows);
    Rgb sum(0.0);
    counts.windows += state.windows.size();
    if (shafts != nullptr && params.exact_outline) {
        // Windows whose shafts hold their occluders: each alone, with those triangles only; or
        // its exact form factor where none reaches above the tangent plane, or none comes
        // near the outline; or nothing where one polygon hides all of the outline
        // (ShaftCache::settle()). The others stay for the whole scene.
        size_t kept = 0;
        for (const EmitterWindow& w : state.windows) {
            const Shaft& shaft = shafts->find(w.emitter, eye, *lookup);
            if (shaft.whole_scene) {
                state.windows[kept++] = w;
            } else if (!shafts->reaches_above(shaft, eye, n)) {
                ++counts.windows_clear;
                sum += unoccluded_light(w, emitters);
            } else if (const ShaftVerdict verdict =
                           shafts->settle(shaft, w,
                                          std::span(state.outline)
                                              .subspan(static_cast<size_t>(w.first_vertex),
                                                       static_cast<size_t>(w.vertex_count)),
                                          eye, frame, lookup->settle);
                       verdict != ShaftVerdict::rasterize) {
                if (verdict == ShaftVerdict::clear) {
                    ++counts.windows_outline_clear;
                    sum += unoccluded_light(w, emitters);
                } else {
                    ++counts.windows_umbra;
                }
            } else {
                MultiView view;
                view.origin = eye;
                view.frame = frame;
                view.near = static_cast<float>(params.hemicube.near);
                view.face_count = 1;
                view.faces[0] = w.view;
                counts.window_pixels += static_cast<uint64_t>(w.pixels());
                rasterize(shaft.scene, view, std::span(state.targets).first(1), scratch, stats);
                sum += sum_window(w, state.targets[0], emitters, state);
            }
        }
        state.windows.resize(kept);
    }
    const size_t count = state.windows.size();
    for (size_t first = 0; first < count; first += kWindowsPerView) {
        const int faces = static_cast<int>(std::min<size_t>(kWindowsPerView, count - first));
        MultiView view;
        view.origin = eye;
        view.frame = frame;
        view.near = static_cast<float>(params.hemicube.near);
        view.face_count = faces;
        for (int k = 0; k < faces; ++k) {
            view.faces[k] = state.windows[first + k].view;
            counts.window_pixels += static_cast<uint64_t>(state.windows[first + k].pixels());
        }
        vsp.render(view, state.targets, scratch, stats);
        for (int k = 0; k < faces; ++k)
            sum += sum_window(state.windows[first + k], state.targets[k], emitters, state);
    }
    return sum;
}

}  // namespace hcrt
