#include "render/render_stats.h"

namespace hcrt {

RenderStats& RenderStats::operator+=(const RenderStats& o) {
    item_buffer_seconds += o.item_buffer_seconds;
    shading_seconds += o.shading_seconds;
    pixels += o.pixels;
    boxes += o.boxes;
    samples += o.samples;
    subdivisions += o.subdivisions;
    hemicubes += o.hemicubes;
    windows += o.windows;
    window_pixels += o.window_pixels;
    windows_clear += o.windows_clear;
    windows_outline_clear += o.windows_outline_clear;
    windows_umbra += o.windows_umbra;
    frusta += o.frusta;
    primary_item_buffer += o.primary_item_buffer;
    primary_candidates += o.primary_candidates;
    primary_ray_cast += o.primary_ray_cast;
    exact_evaluations += o.exact_evaluations;
    gathers += o.gathers;
    interpolated += o.interpolated;
    raster += o.raster;
    return *this;
}

}  // namespace hcrt
