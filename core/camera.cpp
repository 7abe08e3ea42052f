#include "core/camera.h"

#include "core/check.h"

namespace hcrt {

CameraFrame make_camera_frame(const Camera& camera) {
    CameraFrame f;
    f.eye = camera.eye;
    f.forward = glm::normalize(camera.look_at - camera.eye);
    // Right-handed world, screen x to the right: right = forward x up.
    f.right = glm::normalize(glm::cross(f.forward, camera.up));
    f.up = glm::cross(f.right, f.forward);
    f.width = camera.width;
    f.height = camera.height;
    f.pixels_per_unit = 0.5 * camera.height / std::tan(0.5 * radians(camera.fov_deg));
    HCRT_CHECK(std::isfinite(f.pixels_per_unit) && f.pixels_per_unit > 0.0);
    return f;
}

}  // namespace hcrt
