#pragma once
// The integrator: a scene to an image with the paper's method.
//
// The image is rendered in item-buffer boxes of render.box x render.box pixels, handed to the
// render's threads in row-major order by a BoxQueue (render/output/box_queue.h), which gives the
// finished pixels to the caller whole, in bands or in tiles (ImageStream). A box's item
// buffer (polygon IDs and depth, from the visible-surface processor) is rasterized at the
// finest sample resolution of the box; then each pixel's samples are evaluated: primary
// surface from the item buffer plus an exact intersection, diffuse light from a hemi-cube
// (eq. 4), specular light from a reflection frustum (eq. 5), recursively.
//
// Sampling (docs/rendering.md): a pixel is split into a grid x grid cells. Without adaptive
// supersampling each cell gets one sample at its centre, jittered within the cell with
// xy_jitter. With adaptive supersampling to depth D, a cell's value comes from samples at its
// corners, subdivided where they differ by more than the threshold, down to D levels; corner
// samples are shared between neighbouring cells and levels, and with xy_jitter each is
// jittered within the square of the coarsest level it belongs to. Orientation jitter turns
// each sample's hemi-cube by a random angle. Every random number derives from (seed, sample
// position), so an image is bit-identical at any thread count, and a crop renders the same
// pixels as the full image.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/cancelled.h"
#include "core/image/image.h"
#include "core/scene/scene.h"
#include "render/output/box_queue.h"
#include "render/output/pixel_rect.h"
#include "render/render_stats.h"

namespace hcrt {

// How the image leaves the render (render/output/box_queue.h).
struct ImageStream {
    // whole: RenderResult::image holds the image. bands or tiles: `write` receives them as they
    // are finished (from the render's threads, never two at once) and RenderResult::image is
    // empty, so a render holds a few bands or boxes of pixels, never the whole image.
    ImageDelivery delivery = ImageDelivery::whole;
    std::function<void(const Image&)> write;
    // Render threads in other processes that take boxes from this one (bands_held()).
    int threads_elsewhere = 0;
};

// A render that is one process of several (render/distributed/distributed.h) takes its boxes from,
// and hands their pixels to, the process that holds the queue.
class BoxExchange {
  public:
    virtual ~BoxExchange() = default;
    // The next box to render (an index into BoxQueue's boxes), or -1 when none is left.
    // Called from the render's threads.
    virtual long next() = 0;
    // Box i is finished: `pixels` holds its part inside the crop.
    virtual void done(size_t i, const Image& pixels) = 0;
};

struct RenderOptions {
    int threads = 0;  // 0: all hardware threads; 1: serial
    std::optional<PixelRect> crop;
    bool aovs = false;  // add the AOV channels (docs/outputs.md)
    VspKind vsp = VspKind::raster;
    // Called after each item-buffer box with the fraction done, from worker threads (never
    // two at once); returning false cancels the render.
    std::function<bool(double)> progress;
    // When given, checked before every pixel: once it is true the render stops within a pixel
    // and render_image throws RenderCancelled (a signal handler may set it).
    const std::atomic<bool>* cancel = nullptr;
    // Called with the fraction of the radiosity pre-pass done (render.indirect = radiosity),
    // from one thread at a time, before the render's own progress starts.
    std::function<void(double)> prepass_progress;
    // An MPI job's radiosity pre-pass: this process's part of the rows and the exchange that
    // gives every part all of them (RadiosityParams::part, parts and share).
    int prepass_part = 0, prepass_parts = 1;
    std::function<void(std::vector<double>&, const std::vector<int>&)> prepass_share;
    ImageStream stream;
    // When given, boxes come from and go to another process instead of this render's queue.
    BoxExchange* exchange = nullptr;
    // When given, run on a thread of its own beside the render's threads: it hands boxes of
    // the queue to other processes and returns when the queue is done or stopped, with ""
    // or an error, which render_image then throws as std::runtime_error.
    std::function<std::string(BoxQueue&)> serve;
    // A checkpoint (render/output/checkpoint.h). `stored_box(i)`: box i's kept pixels from
    // before, delivered in its turn instead of rendered, or null. `box_done`: each box
    // rendered, here or elsewhere, with its kept pixels (BoxQueue::on_box). The pre-passes'
    // solution from before, used instead of solving them again, and where one just solved
    // goes.
    std::function<const float*(size_t)> stored_box;
    std::function<void(size_t, const float*, size_t)> box_done;
    const std::vector<double>* prepass_restored = nullptr;
    std::function<void(const std::vector<double>&)> prepass_save;
};

struct RenderResult {
    Image image;
    RenderStats stats;
};

RenderResult render_image(const Scene& scene, const RenderOptions& options);

// The item-buffer box size a render uses: render.box, made smaller where the sampling is so
// fine that a box's lattice would pass 1025 x 1025 points.
int item_buffer_box_size(const RenderSettings& settings);

// The most bands (rows of boxes) a streamed render holds at once: enough that `threads` render
// threads never wait for the first band to be finished.
int bands_held(const PixelRect& crop, int box_size, int threads);

// The channel names of a rendered image: R, G, B, then the AOVs if asked for.
// The AOV channels after R, G, B, in order (docs/outputs.md): their names and offsets in one
// place, used by image_channels() and by the integrator that fills them.
enum AovChannel : int {
    kAovPositionX,
    kAovPositionY,
    kAovPositionZ,
    kAovNormalX,
    kAovNormalY,
    kAovNormalZ,
    kAovAlbedoR,
    kAovAlbedoG,
    kAovAlbedoB,
    kAovObjectId,
    kAovPolygonId,
    kAovDepth,
    kAovCount
};
inline constexpr const char* kAovNames[kAovCount] = {"P.X",
                                                     "P.Y",
                                                     "P.Z",
                                                     "N.X",
                                                     "N.Y",
                                                     "N.Z",
                                                     "albedo.R",
                                                     "albedo.G",
                                                     "albedo.B",
                                                     kObjectIdChannel,
                                                     kPolygonIdChannel,
                                                     "Z"};

std::vector<std::string> image_channels(bool aovs);

}  // namespace hcrt
