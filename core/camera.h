#pragma once
// The pinhole camera.
//
// Image plane conventions: x grows to the right, y grows downward; pixel (i, j) covers
// [i, i+1] x [j, j+1] in image coordinates, so its centre is (i + 0.5, j + 0.5). Pixels are
// square; `fov_deg` is the vertical field of view. Camera space: `right`, `up` (made
// orthogonal to the view direction) and `forward`, a left-handed screen over a right-handed
// world, as in the Cornell box data (eye looking along +z, up +y, x to the left).

#include "core/math.h"

namespace hcrt {

struct Camera {
    Vec3 eye{0.0, 0.0, -5.0};
    Vec3 look_at{0.0};
    Vec3 up{0.0, 1.0, 0.0};
    double fov_deg = 40.0;
    int width = 512;
    int height = 512;
};

struct CameraFrame {
    Vec3 eye{0.0};
    Vec3 right{1, 0, 0};
    Vec3 up{0, 1, 0};
    Vec3 forward{0, 0, 1};
    double pixels_per_unit = 1.0;  // image-plane scale at unit distance along `forward`
    int width = 1;
    int height = 1;

    // The primary ray through image position (x, y); its direction is not normalized: its
    // component along `forward` is 1.
    Ray ray(double x, double y) const {
        const double u = (x - 0.5 * width) / pixels_per_unit;
        const double v = (0.5 * height - y) / pixels_per_unit;
        return Ray{eye, forward + u * right + v * up};
    }
    // (right, up, forward) coordinates of a world point relative to the eye.
    Vec3 to_camera(const Vec3& p) const {
        const Vec3 d = p - eye;
        return {glm::dot(d, right), glm::dot(d, up), glm::dot(d, forward)};
    }
};

CameraFrame make_camera_frame(const Camera& camera);

}  // namespace hcrt
