#include "raster/view.h"

#include "core/check.h"

namespace hcrt {

void size_target_for(const FaceView& face, RasterTarget& target) {
    if (face.scissor_storage) {
        resize_target_window(target, face.width, face.height, face.scissor.x0, face.scissor.y0,
                             face.scissor.x1, face.scissor.y1);
    } else {
        resize_target(target, face.width, face.height);
    }
}

MultiView make_hemicube_view(const Vec3& origin, const Frame& frame, int n, double near) {
    HCRT_CHECK(n >= 2 && n % 2 == 0);
    MultiView v;
    v.origin = origin;
    v.frame = frame;
    v.near = static_cast<float>(near);
    v.face_count = kHemicubeFaces;
    for (int f = 0; f < kHemicubeFaces; ++f)
        v.faces[f] = make_hemicube_face(f, n, n);
    return v;
}

FaceView make_hemicube_face(int face, int nx, int ny) {
    HCRT_CHECK(nx >= 2 && nx % 2 == 0 && ny >= 2 && ny % 2 == 0);
    const float hx = 0.5f * static_cast<float>(nx), hy = 0.5f * static_cast<float>(ny);
    switch (face) {
        case 0:  // top: a = x, b = y, w = z
            return FaceView{{hx, 0, hx}, {0, hy, hy}, {0, 0, 1}, nx, ny, {}};
        // Sides: (a, b = z, w): +x (y, z, x), -x (-y, z, -x), +y (-x, z, y), -y (x, z, -y).
        case 1:
            return FaceView{{hx, hx, 0}, {0, 0, hy}, {1, 0, 0}, nx, ny / 2, {}};
        case 2:
            return FaceView{{-hx, -hx, 0}, {0, 0, hy}, {-1, 0, 0}, nx, ny / 2, {}};
        case 3:
            return FaceView{{-hx, hx, 0}, {0, 0, hy}, {0, 1, 0}, nx, ny / 2, {}};
        default:
            return FaceView{{hx, -hx, 0}, {0, 0, hy}, {0, -1, 0}, nx, ny / 2, {}};
    }
}

MultiView make_camera_view(const CameraFrame& camera, double x0, double y0, double step, int width,
                           int height, double near) {
    MultiView v;
    v.origin = camera.eye;
    // Local frame (right, down, forward): right x down = forward.
    v.frame.t = camera.right;
    v.frame.b = -camera.up;
    v.frame.n = camera.forward;
    v.near = static_cast<float>(near);
    v.face_count = 1;
    const double scale = camera.pixels_per_unit / step;
    const double cx = (0.5 * camera.width - x0) / step + 0.5;
    const double cy = (0.5 * camera.height - y0) / step + 0.5;
    v.faces[0] = FaceView{
        Vec3f(Vec3(scale, 0, cx)), Vec3f(Vec3(0, scale, cy)), {0, 0, 1}, width, height, {}};
    return v;
}

MultiView make_frustum_view(const Vec3& origin, const Frame& frame, double angle, int k,
                            double near) {
    MultiView v;
    v.origin = origin;
    v.frame = frame;
    v.near = static_cast<float>(near);
    v.face_count = 1;
    const double h = 0.5 * k;
    const double s = h / std::tan(0.5 * angle);
    v.faces[0] = FaceView{Vec3f(Vec3(s, 0, h)), Vec3f(Vec3(0, s, h)), {0, 0, 1}, k, k, {}};
    return v;
}

Vec3 hemicube_pixel_direction(int face, int n, int i, int j) {
    const double a = -1.0 + (i + 0.5) * 2.0 / n;
    const double b = (j + 0.5) * 2.0 / n;
    Vec3 d;
    switch (face) {
        case 0:
            d = Vec3(a, -1.0 + (j + 0.5) * 2.0 / n, 1.0);
            break;
        case 1:
            d = Vec3(1.0, a, b);
            break;
        case 2:
            d = Vec3(-1.0, -a, b);
            break;
        case 3:
            d = Vec3(-a, 1.0, b);
            break;
        default:
            d = Vec3(a, -1.0, b);
            break;
    }
    return glm::normalize(d);
}

}  // namespace hcrt
