#pragma once
// Views: what the rasterizer projects the scene onto.
//
// A view has an eye (`origin`) and a local frame (t, b, n); a point P has local coordinates
// l = (t.(P-O), b.(P-O), n.(P-O)). Each of the view's faces maps l linearly to homogeneous
// (X, Y, W) = (mx.l, my.l, mw.l) and the point lands at pixel position (X/W, Y/W); pixel (i, j)
// has its centre at (i + 0.5, j + 0.5) and the face covers [0, width] x [0, height]. W is the
// distance along the face's axis; geometry with W < near is clipped away, so geometry behind
// the eye contributes nothing. All faces of all views are right-handed in the same way
// (u axis x v axis = viewing direction), so a triangle whose front faces the eye always has
// negative signed area in pixel space.
//
// Hemi-cube (Cohen & Greenberg 1985): the local frame's n is the surface normal. Faces, in this
// order: 0 top (+n), n x n pixels; then the sides +t, -t, +b, -b, each n wide and n/2 high, row
// 0 at the horizon. Top-face pixel (i, j) looks along (-1 + (i + 0.5) 2/n, -1 + (j + 0.5) 2/n, 1);
// side +t pixel (i, j) along (1, -1 + (i + 0.5) 2/n, (j + 0.5) 2/n); the other sides are that
// turned about n by 180 degrees (-t), +90 (+b) and -90 (-b). Pixel centres never lie on a seam
// between faces, so every sampled direction belongs to exactly one face.

#include <array>
#include <climits>
#include <limits>

#include "core/camera.h"
#include "core/math.h"
#include "raster/target.h"

namespace hcrt {

enum class CullMode : uint8_t { none, back, front };

// A rectangle of pixels [x0, x1) x [y0, y1).
struct Scissor {
    int x0 = 0;
    int y0 = 0;
    int x1 = INT_MAX;
    int y1 = INT_MAX;
};

struct FaceView {
    Vec3f mx{1, 0, 0};
    Vec3f my{0, 1, 0};
    Vec3f mw{0, 0, 1};
    int width = 1;
    int height = 1;
    Scissor scissor;  // clamped to the face
    // The target holds only the tiles the scissor touches (a window of a large face), not the
    // whole face: see resize_target_window().
    bool scissor_storage = false;
    // Triangles with every vertex farther than this along W are not drawn (nothing beyond an
    // emitter's plane can hide it).
    float far_cull = std::numeric_limits<float>::infinity();
    // One more half-space of the view's local frame, dot(keep, l) >= 0, outside which
    // geometry may be culled (zero: none). Pixels that look outside it are undefined.
    Vec3f keep{0.0f};
};

// Sizes and clears a face's target: the whole face, or its scissor's tiles.
void size_target_for(const FaceView& face, RasterTarget& target);

inline constexpr int kMaxFaces = 5;
inline constexpr int kHemicubeFaces = 5;

struct MultiView {
    Vec3 origin{0.0};
    Frame frame;
    float near = 1e-6f;
    CullMode cull = CullMode::none;  // occluders block from both sides by default
    int face_count = 1;
    std::array<FaceView, kMaxFaces> faces;
};

// The five faces of a hemi-cube of resolution n (even) at `origin`, oriented by `frame`.
MultiView make_hemicube_view(const Vec3& origin, const Frame& frame, int n, double near);

// Face f of a hemi-cube whose faces are divided into nx columns and ny rows over the whole
// face width (both even; the sides have ny / 2 rows): the face of make_hemicube_view() when
// nx = ny = n. Pixel (i, j) covers a in [-1 + 2 i / nx, -1 + 2 (i + 1) / nx] and b in
// [-1 + 2 j / ny, ...] on the top face, [2 j / ny, 2 (j + 1) / ny] on a side.
FaceView make_hemicube_face(int face, int nx, int ny);

// A camera item-buffer box: raster pixel (i, j) samples image position
// (x0 + i * step, y0 + j * step) of the camera (the lattice points of the box).
MultiView make_camera_view(const CameraFrame& camera, double x0, double y0, double step, int width,
                           int height, double near);

// A reflection frustum: k x k pixels over a square of full opening angle `angle` (radians)
// centred on `direction` (unit); pixel (i, j) looks along
// n + tan(angle/2) ((-1 + (i + 0.5) 2/k) t + (-1 + (j + 0.5) 2/k) b).
MultiView make_frustum_view(const Vec3& origin, const Frame& frame, double angle, int k,
                            double near);

// The unit direction (in the view's local frame) through the centre of pixel (i, j) of a
// hemi-cube face.
Vec3 hemicube_pixel_direction(int face, int n, int i, int j);

}  // namespace hcrt
