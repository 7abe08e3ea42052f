// The Embree 3 visible-surface processor: one ray per pixel centre, 16-wide packets.
//
// It sees exactly the rasterizer's float geometry (the RasterScene, relative to its centre),
// so differences between the two come from the methods alone: snapping and the fill rule at
// triangle edges, and rounding at depth ties.

#include <embree3/rtcore.h>

#include <stdexcept>

#include "core/check.h"
#include "raster/visible_surface_processor.h"

namespace hcrt {
namespace {

class EmbreeVsp final : public VisibleSurfaceProcessor {
  public:
    explicit EmbreeVsp(const RasterScene& scene) : m_scene(scene) {
        m_device = rtcNewDevice(nullptr);
        if (!m_device) throw std::runtime_error("Embree: cannot create a device");
        m_handle = rtcNewScene(m_device);
        rtcSetSceneBuildQuality(m_handle, RTC_BUILD_QUALITY_HIGH);
        const size_t nt = scene.triangle_count();
        if (nt > 0) {
            RTCGeometry geom = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_TRIANGLE);
            float* vb = static_cast<float*>(
                rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), scene.vertex_count()));
            for (size_t v = 0; v < scene.vertex_count(); ++v) {
                vb[3 * v] = scene.vx[v];
                vb[3 * v + 1] = scene.vy[v];
                vb[3 * v + 2] = scene.vz[v];
            }
            unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
                geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
            m_normals.resize(nt);
            for (const RasterCluster& c : scene.clusters) {
                for (uint32_t k = 0; k < c.triangle_count; ++k) {
                    const uint32_t t = c.first_triangle + k;
                    const uint32_t a = c.first_vertex + scene.i0[t],
                                   b = c.first_vertex + scene.i1[t],
                                   d = c.first_vertex + scene.i2[t];
                    ib[3 * t] = a;
                    ib[3 * t + 1] = b;
                    ib[3 * t + 2] = d;
                    const Vec3 pa(scene.vx[a], scene.vy[a], scene.vz[a]);
                    const Vec3 pb(scene.vx[b], scene.vy[b], scene.vz[b]);
                    const Vec3 pd(scene.vx[d], scene.vy[d], scene.vz[d]);
                    m_normals[t] = glm::cross(pb - pa, pd - pa);
                }
            }
            rtcCommitGeometry(geom);
            rtcAttachGeometry(m_handle, geom);
            rtcReleaseGeometry(geom);
        }
        rtcCommitScene(m_handle);
    }
    ~EmbreeVsp() override {
        rtcReleaseScene(m_handle);
        rtcReleaseDevice(m_device);
    }

    const char* name() const override { return "embree"; }

    void render(const MultiView& view, std::span<RasterTarget> targets, RasterScratch&,
                RasterStats& stats) const override {
        HCRT_CHECK(view.cull == CullMode::none);
        ++stats.views;
        stats.faces += static_cast<uint64_t>(view.face_count);
        const Vec3 eye = view.origin - m_scene.centre;
        for (int f = 0; f < view.face_count; ++f) {
            const FaceView& face = view.faces[f];
            RasterTarget& target = targets[f];
            size_target_for(face, target);
            // Direction through pixel position (u, v) with unit W: d = M^-1 (u, v, 1), mapped to
            // the world; linear in (u, v), so rows step by constant vectors.
            const Mat3 m = glm::transpose(Mat3(Vec3(face.mx), Vec3(face.my), Vec3(face.mw)));
            const Mat3 to_world = Mat3(view.frame.t, view.frame.b, view.frame.n) * glm::inverse(m);
            const Vec3f d00(to_world * Vec3(0.5, 0.5, 1.0));
            const Vec3f du(to_world * Vec3(1.0, 0.0, 0.0));
            const Vec3f dv(to_world * Vec3(0.0, 1.0, 0.0));
            const Vec3f org(eye);
            const int x0 = std::clamp(face.scissor.x0, 0, face.width);
            const int x1 = std::clamp(face.scissor.x1, x0, face.width);
            const int y0 = std::clamp(face.scissor.y0, 0, face.height);
            const int y1 = std::clamp(face.scissor.y1, y0, face.height);
            for (int y = y0; y < y1; ++y) {
                for (int xs = x0; xs < x1; xs += 16) {
                    // Embree requires 64-byte alignment for 16-wide packets.
                    alignas(64) RTCRayHit16 rh;
                    alignas(64) int valid[16];
                    for (int l = 0; l < 16; ++l) {
                        const int x = xs + l;
                        valid[l] = x < x1 ? -1 : 0;
                        const Vec3f d =
                            d00 + static_cast<float>(x) * du + static_cast<float>(y) * dv;
                        rh.ray.org_x[l] = org.x;
                        rh.ray.org_y[l] = org.y;
                        rh.ray.org_z[l] = org.z;
                        rh.ray.dir_x[l] = d.x;
                        rh.ray.dir_y[l] = d.y;
                        rh.ray.dir_z[l] = d.z;
                        rh.ray.tnear[l] = view.near;
                        rh.ray.tfar[l] = std::numeric_limits<float>::infinity();
                        rh.ray.mask[l] = ~0u;
                        rh.ray.time[l] = 0.0f;
                        rh.ray.flags[l] = 0;
                        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
                        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
                    }
                    RTCIntersectContext context;
                    rtcInitIntersectContext(&context);
                    rtcIntersect16(valid, m_handle, &context, &rh);
                    for (int l = 0; l < 16 && xs + l < x1; ++l) {
                        if (rh.hit.geomID[l] == RTC_INVALID_GEOMETRY_ID) continue;
                        const uint32_t t = rh.hit.primID[l];
                        const Vec3 dir(rh.ray.dir_x[l], rh.ray.dir_y[l], rh.ray.dir_z[l]);
                        const bool back = glm::dot(m_normals[t], dir) > 0.0;
                        const size_t i = target.index(xs + l, y);
                        target.depth[i] = 1.0f / rh.ray.tfar[l];
                        target.id[i] = encode_id(m_scene.id[t], back);
                        ++stats.pixels_written;
                    }
                }
            }
        }
    }

  private:
    const RasterScene& m_scene;
    RTCDevice m_device = nullptr;
    RTCScene m_handle = nullptr;
    std::vector<Vec3> m_normals;  // per triangle, right-hand winding
};

}  // namespace

std::unique_ptr<VisibleSurfaceProcessor> make_embree_vsp(const RasterScene& scene) {
    return std::make_unique<EmbreeVsp>(scene);
}

}  // namespace hcrt
