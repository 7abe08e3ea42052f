#include "render/light_directed.h"

#include <algorithm>
#include <cmath>

#include "core/check.h"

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
        for (int f = 0; f < kHemicubeFaces; ++f) {
            // The face at two pixels across: u = X / W in [0, 2] is a + 1, v = Y / W is b + 1
            // (top) or b (sides). Clip to the face's pyramid: 0 <= X <= 2 W, 0 <= Y <= h W.
            const FaceView unit = make_hemicube_face(f, 2, 2);
            const Vec3 mx(unit.mx), my(unit.my), mw(unit.mw);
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
            for (size_t i = 0; i < b.size(); ++i) {
                const double w = glm::dot(mw, b[i]);
                if (!(w > 0.0)) {
                    unbounded = true;  // a vertex at the eye: the projection may fill the face
                    break;
                }
                const double u = glm::dot(mx, b[i]) / w, v = glm::dot(my, b[i]) / w;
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
            if (!(eu > 0.0) || !(ev > 0.0) || !(area > 0.0)) continue;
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
            if (win.x1 > win.x0 && win.y1 > win.y0) out.push_back(win);
        }
    }
}

Rgb sum_window(const EmitterWindow& w, const RasterTarget& target, const EmitterTable& emitters,
               LightDirectedState& state) {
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
    // Corner terms at grid point (i, j) of the window (times 2 pi): see rectangle_form_factor().
    auto corner = [&](int i, int j) {
        const double a = state.line_a[i], qa = state.line_qa[i];
        const double b = state.line_b[j], qb = state.line_qb[j];
        if (top) return a * qa * std::atan(b * qa) + b * qb * std::atan(a * qb);
        return qb * std::atan(a * qb);
    };
    auto run_value = [&](int s, int e, int j) {  // columns [s, e) of row j, window-relative
        const double v = corner(e, j + 1) - corner(s, j + 1) - corner(e, j) + corner(s, j);
        return top ? v : -v;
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
