#pragma once
// The visible-surface processor interface: a whole stage that can be swapped.
//
// Given a view (item-buffer box, hemi-cube, reflection frustum), a processor fills each face's
// target with the stored ID and depth of what every pixel centre sees. Two implementations:
// the tile rasterizer (ours, the default) and an Embree 3 ray caster (one ray per pixel
// centre), which tests use as an independent oracle and benchmarks as the peer.

#include <memory>
#include <span>
#include <string>

#include "raster/rasterizer.h"

namespace hcrt {

class VisibleSurfaceProcessor {
  public:
    virtual ~VisibleSurfaceProcessor() = default;
    virtual const char* name() const = 0;
    // Resizes and fills targets[0 .. view.face_count). `scratch` is per-thread memory.
    virtual void render(const MultiView& view, std::span<RasterTarget> targets,
                        RasterScratch& scratch, RasterStats& stats) const = 0;
};

class TileRasterizerVsp final : public VisibleSurfaceProcessor {
  public:
    explicit TileRasterizerVsp(const RasterScene& scene) : m_scene(scene) {}
    const char* name() const override { return "raster"; }
    void render(const MultiView& view, std::span<RasterTarget> targets, RasterScratch& scratch,
                RasterStats& stats) const override {
        rasterize(m_scene, view, targets, scratch, stats);
    }

  private:
    const RasterScene& m_scene;
};

// The Embree processor; it supports CullMode::none only (occluders block from both sides).
std::unique_ptr<VisibleSurfaceProcessor> make_embree_vsp(const RasterScene& scene);

}  // namespace hcrt
