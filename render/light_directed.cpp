#include "render/light_directed.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "core/check.h"
#include "core/form_factor.h"

namespace hcrt {
namespace {

// Keeps the part of `in` where f(v) = dot(plane, v) >= 0 (Sutherland-Hodgman), into `out`.
void clip_polygon(const std::vector<Vec3>& in, const Vec3& plane, std::vector<Vec3>& out) {
    out.clear();
    const size_t count = in.size();
    for (size_t i = 0; i < count; ++i) {
        const Vec3& a = in[i];
        const Vec3& b = in[(i + 1) % count];
        const double fa = glm::dot(plane, a), fb = glm::dot(plane, b);
        if (fa >= 0.0) out.push_back(a);
        if ((fa >= 0.0) != (fb >= 0.0)) out.push_back(a + (fa / (fa - fb)) * (b - a));
    }
}

// Keeps the part of `in` where s * (p[axis] - bound) >= 0, into `out`.
void clip_outline(std::span<const Vec2> in, int axis, double bound, double s,
                  std::vector<Vec2>& out) {
    out.clear();
    const size_t count = in.size();
    for (size_t i = 0; i < count; ++i) {
        const Vec2& a = in[i];
        const Vec2& b = in[(i + 1) % count];
        const double fa = s * (a[axis] - bound), fb = s * (b[axis] - bound);
        if (fa >= 0.0) out.push_back(a);
        if ((fa >= 0.0) != (fb >= 0.0)) out.push_back(a + (fa / (fa - fb)) * (b - a));
    }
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

int round_up_even(double x) {
    const double c = std::ceil(0.5 * std::min(x, 1e9));
    return 2 * static_cast<int>(std::max(c, 1.0));
}

}  // namespace

void find_emitter_windows(const Scene& scene, const EmitterTable& emitters,
                          const LightDirectedParams& params, const Vec3& eye, const Frame& frame,
                          LightDirectedState& state, std::vector<EmitterWindow>& out) {
    const int n = params.hemicube.n;
    const double k = params.k;
    for (uint32_t e = 0; e < emitters.count(); ++e) {
        const int poly = static_cast<int>(emitters.polygon_of[e]);
        const Polygon& pg = scene.polygons[poly];
        // Only the side of the emitter the eye is on can be seen.
        const double side = glm::dot(pg.normal, eye) - pg.offset;
        const Rgb& intensity = emitters.intensity[2 * e + (side > 0.0 ? 0 : 1)];
        if (side == 0.0 || intensity == Rgb(0.0)) continue;
        state.polygon.clear();
        for (int i = 0; i < pg.vertex_count; ++i)
            state.polygon.push_back(frame.to_local(scene.polygon_vertex(poly, i) - eye));
        const Vec3 normal = frame.to_local(pg.normal);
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
            // Bounding box and area of the projection.
            double u0 = 2.0, u1 = 0.0, v0 = h, v1 = 0.0, area = 0.0;
            bool unbounded = false;
            double pu = 0.0, pv = 0.0, fu = 0.0, fv = 0.0;
            const size_t first_vertex = state.outline.size();
            for (size_t i = 0; i < b.size(); ++i) {
                const double w = glm::dot(mw, b[i]);
                if (!(w > 0.0)) {
                    unbounded = true;  // a vertex at the eye: the projection may fill the face
                    break;
                }
                const double u = glm::dot(mx, b[i]) / w, v = glm::dot(my, b[i]) / w;
                state.outline.emplace_back(u, v);
                u0 = std::min(u0, u);
                u1 = std::max(u1, u);
                v0 = std::min(v0, v);
                v1 = std::max(v1, v);
                if (i == 0) {
                    fu = u;
                    fv = v;
                } else {
                    area += pu * v - u * pv;
                }
                pu = u;
                pv = v;
            }
            area = std::abs(0.5 * (area + pu * fv - fu * pv));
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
            if (unbounded || !(eu > 0.0) || !(ev > 0.0) || !(area > 0.0)) {
                state.outline.resize(first_vertex);
                if (!unbounded) continue;
            }
            // Pixels shaped like the box, so that the projection covers about k x k of them;
            // then at most kMaxWindowPixels over the box.
            const double fill = std::min(area / (eu * ev), 1.0);
            double scale = std::sqrt(fill) / std::max(k, 1.0);  // pixel side over box side
            const double pixels = 1.0 / (scale * scale);
            const double cap = params.max_window_pixels;
            if (pixels > cap) scale *= std::sqrt(pixels / cap);
            EmitterWindow win;
            win.face = f;
            win.emitter = e;
            win.stored = 2 * e + (side > 0.0 ? 0 : 1);
            win.first_vertex = static_cast<int>(first_vertex);
            win.vertex_count = static_cast<int>(state.outline.size() - first_vertex);
            if (!params.exact_outline) {
                win.vertex_count = 0;
                state.outline.resize(first_vertex);
            }
            win.form_factor = std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), b));
            win.plane_depth = glm::transpose(unit.inverse) * normal / (-side);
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
            if (win.x1 > win.x0 && win.y1 > win.y0) {
                out.push_back(win);
            } else {
                state.outline.resize(first_vertex);
            }
        }
    }
}

namespace {

// The exact outline's sum (see sum_window()).
Rgb sum_window_outline(const EmitterWindow& w, const RasterTarget& target,
                       const EmitterTable& emitters, LightDirectedState& state) {
    const double du = 2.0 / w.nx, dv = 2.0 / w.ny;
    const uint32_t front = w.stored & ~1u, back = front + 1;
    const Mat3& inverse = unit_face(w.face).inverse;
    const std::span<const Vec2> outline(state.outline.data() + w.first_vertex,
                                        static_cast<size_t>(w.vertex_count));
    // A pixel is occluded when it sees a surface nearer than the emitter's plane (1 / W larger
    // by more than float rounding).
    auto occluded = [&](int x, int y, double u, double v) {
        const uint32_t stored = target.id_at(x, y);
        if (stored == front || stored == back || stored == kNoId) return false;
        const double plane = glm::dot(w.plane_depth, Vec3(u, v, 1.0));
        return !(plane > 0.0) || double(target.depth_at(x, y)) > plane * (1.0 + 1e-5);
    };
    double hidden = 0.0;
    for (int y = w.y0; y < w.y1; ++y) {
        const double v = (y + 0.5) * dv;
        int x = w.x0;
        while (x < w.x1) {
            if (!occluded(x, y, (x + 0.5) * du, v)) {
                ++x;
                continue;
            }
            const int s = x;
            while (x < w.x1 && occluded(x, y, (x + 0.5) * du, v))
                ++x;
            // The part of the emitter's projection under the run's rectangle.
            clip_outline(outline, 0, s * du, 1.0, state.piece);
            clip_outline(state.piece, 0, x * du, -1.0, state.piece2);
            clip_outline(state.piece2, 1, y * dv, 1.0, state.piece);
            clip_outline(state.piece, 1, (y + 1) * dv, -1.0, state.piece2);
            if (state.piece2.size() < 3) continue;
            state.lifted.clear();
            for (const Vec2& q : state.piece2)
                state.lifted.push_back(inverse * Vec3(q, 1.0));
            hidden += std::abs(polygon_form_factor(Vec3(0.0), Vec3(0, 0, 1), state.lifted));
        }
    }
    return (w.form_factor - hidden) * emitters.intensity[w.stored];
}

}  // namespace

Rgb sum_window(const EmitterWindow& w, const RasterTarget& target, const EmitterTable& emitters,
               LightDirectedState& state) {
    if (w.vertex_count >= 3) return sum_window_outline(w, target, emitters, state);
    const bool top = w.face == 0;
    const int cols = w.x1 - w.x0 + 1, rows = w.y1 - w.y0 + 1;
    // The window's grid lines: a = -1 + 2 i / nx; b = -1 + 2 j / ny (top) or 2 j / ny.
    state.line_a.resize(cols);
    state.line_qa.resize(cols);
    state.line_b.resize(rows);
    state.line_qb.resize(rows);
    for (int i = 0; i < cols; ++i) {
        const double a = -1.0 + 2.0 * (w.x0 + i) / w.nx;
        state.line_a[i] = a;
        state.line_qa[i] = 1.0 / std::sqrt(1.0 + a * a);
    }
    for (int j = 0; j < rows; ++j) {
        const double b = (top ? -1.0 : 0.0) + 2.0 * (w.y0 + j) / w.ny;
        state.line_b[j] = b;
        state.line_qb[j] = 1.0 / std::sqrt(1.0 + b * b);
    }
    // A run of pixels [s, e) (window-relative columns) of row j, times 2 pi: the corner terms
    // of rectangle_form_factor(), paired so that each pair of arc tangents along one grid line
    // is one, atan(x) - atan(y) = atan((x - y) / (1 + x y)) (here |x y| < 1), which also keeps
    // the small differences of neighbouring lines exact to rounding.
    const double* la = state.line_a.data();
    const double* qa = state.line_qa.data();
    const double* lb = state.line_b.data();
    const double* qb = state.line_qb.data();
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
                          RasterScratch& scratch, RasterStats& stats, LightDirectedCounts& counts) {
    if (emitters.empty()) return Rgb(0.0);
    const Frame frame = rotate_about_normal(make_frame(n), angle);
    const Vec3 eye = p + params.hemicube.offset * n;
    state.windows.clear();
    state.outline.clear();
    find_emitter_windows(scene, emitters, params, eye, frame, state, state.windows);
    Rgb sum(0.0);
    const size_t count = state.windows.size();
    for (size_t first = 0; first < count; first += kWindowsPerView) {
        const int faces = static_cast<int>(std::min<size_t>(kWindowsPerView, count - first));
        MultiView view;
        view.origin = eye;
        view.frame = frame;
        view.near = static_cast<float>(params.hemicube.near);
        view.face_count = faces;
        for (int k = 0; k < faces; ++k) {
            const EmitterWindow& w = state.windows[first + k];
            FaceView face = make_hemicube_face(w.face, w.nx, w.ny);
            face.scissor = Scissor{w.x0, w.y0, w.x1, w.y1};
            face.scissor_storage = true;
            view.faces[k] = face;
            counts.window_pixels += static_cast<uint64_t>(w.pixels());
        }
        vsp.render(view, state.targets, scratch, stats);
        for (int k = 0; k < faces; ++k)
            sum += sum_window(state.windows[first + k], state.targets[k], emitters, state);
    }
    counts.windows += count;
    return sum;
}

}  // namespace hcrt
