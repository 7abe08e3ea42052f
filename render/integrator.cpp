#include "render/integrator.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/check.h"
#include "core/random.h"
#include "render/item_buffer_box.h"
#include "render/output/box_queue.h"

namespace hcrt {
namespace {

// A linear value as a display shows it: clipped to [0, 1], sRGB-encoded.
double display_value(double linear) {
    const double v = std::clamp(linear, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

// Sample keys: centre samples of cells and corner samples of the adaptive lattice are
// different places even where their integer coordinates coincide.
uint64_t cell_key(int64_t ci, int64_t cj) {
    return hash_combine(1, key2(ci, cj));
}
uint64_t corner_key(int64_t gi, int64_t gj) {
    return hash_combine(2, key2(gi, gj));
}

Rgb clip_intensity(Rgb c, double clip) {
    if (clip > 0.0) c = glm::clamp(c, Rgb(0.0), Rgb(clip));
    return c;
}

// One item-buffer box of the image: its pixels, lattice and samples.
class BoxRenderer {
  public:
    BoxRenderer(const RenderContext& ctx, ThreadState& ts, const PixelRect& box,
                const PixelRect& crop, Image& image, const std::atomic<bool>* cancel)
        : m_ctx(ctx),
          m_ts(ts),
          m_s(ctx.settings),
          m_box(box),
          m_crop(crop),
          m_image(image),
          m_cancel(cancel) {
        m_depth = m_s.adaptive_depth;
        m_grid = m_s.grid;
        m_per_pixel = m_depth > 0 ? m_grid << m_depth : m_grid;
    }

    void render() {
        const Clock::time_point start = Clock::now();
        const double step = 1.0 / m_per_pixel;
        const int w = m_box.x1 - m_box.x0, h = m_box.y1 - m_box.y0;
        if (m_depth > 0) {
            // Corners of the finest cells, both edges included.
            m_lattice_w = w * m_per_pixel + 1;
            m_lattice_h = h * m_per_pixel + 1;
            m_ibb = make_item_buffer_box(m_ctx, m_box.x0, m_box.y0, step, m_lattice_w, m_lattice_h,
                                         m_ts.item_buffer, m_ts);
            m_ts.lattice.assign(static_cast<size_t>(m_lattice_w) * m_lattice_h, Rgb(0.0));
            m_ts.lattice_done.assign(static_cast<size_t>(m_lattice_w) * m_lattice_h, 0);
        } else {
            // Centres of the cells.
            m_ibb = make_item_buffer_box(m_ctx, m_box.x0 + 0.5 * step, m_box.y0 + 0.5 * step, step,
                                         w * m_per_pixel, h * m_per_pixel, m_ts.item_buffer, m_ts);
        }
        const Clock::time_point shading = Clock::now();
        m_ts.stats.item_buffer_seconds += std::chrono::duration<double>(shading - start).count();
        ++m_ts.stats.boxes;

        const int x0 = std::max(m_box.x0, m_crop.x0), x1 = std::min(m_box.x1, m_crop.x1);
        const int y0 = std::max(m_box.y0, m_crop.y0), y1 = std::min(m_box.y1, m_crop.y1);
        for (int py = y0; py < y1; ++py) {
            for (int px = x0; px < x1; ++px) {
                if (m_cancel && m_cancel->load(std::memory_order_relaxed)) return;
                Rgb sum(0.0);
                for (int cj = 0; cj < m_grid; ++cj) {
                    for (int ci = 0; ci < m_grid; ++ci) {
                        const int64_t gx = int64_t{px} * m_grid + ci,
                                      gy = int64_t{py} * m_grid + cj;
                        if (m_depth > 0) {
                            sum +=
                                cell_value(0, gx << m_depth, gy << m_depth, int64_t{1} << m_depth);
                        } else {
                            sum += centre_sample(gx, gy);
                        }
                    }
                }
                const Rgb value = sum / double(m_grid * m_grid);
                float* out = m_image.at(px - m_image.x, py - m_image.y);
                out[0] = static_cast<float>(value.r);
                out[1] = static_cast<float>(value.g);
                out[2] = static_cast<float>(value.b);
                ++m_ts.stats.pixels;
            }
        }
        m_ts.stats.shading_seconds += seconds_since(shading);
    }

  private:
    // A sample at image position (x, y); (i, j) is its lattice point when not jittered.
    Rgb sample(double x, double y, int i, int j, uint64_t key) {
        // Once cancelled, the rest of the pixel costs nothing: the image is dropped anyway, and
        // a pixel of many samples at a large n would otherwise take its whole time to end.
        if (m_cancel && m_cancel->load(std::memory_order_relaxed)) return Rgb(0.0);
        ++m_ts.stats.samples;
        const auto hit = primary_hit(m_ctx, m_ibb, x, y, i, j, m_ts.stats);
        if (!hit) return Rgb(0.0);
        const Ray ray = m_ctx.camera.ray(x, y);
        return clip_intensity(shade(m_ctx, m_ts, *hit, ray.dir, 0, key), m_s.clip);
    }

    // Without adaptive supersampling: one sample at the centre of cell (ci, cj), in cells of
    // the whole image, jittered within the cell.
    Rgb centre_sample(int64_t ci, int64_t cj) {
        const uint64_t key = cell_key(ci, cj);
        const double cell = 1.0 / m_grid;
        double x = (ci + 0.5) * cell, y = (cj + 0.5) * cell;
        int i = static_cast<int>(ci - int64_t{m_box.x0} * m_grid);
        int j = static_cast<int>(cj - int64_t{m_box.y0} * m_grid);
        if (m_s.xy_jitter) {
            x += (random01(m_s.seed, key, 0, kDimJitterX) - 0.5) * cell;
            y += (random01(m_s.seed, key, 0, kDimJitterY) - 0.5) * cell;
            i = j = -1;
        }
        return sample(x, y, i, j, key);
    }

    // A corner sample at lattice point (gi, gj) of the whole image's finest lattice, cached
    // for the box. Jittered within the square of the coarsest level the point belongs to.
    const Rgb& corner_sample(int64_t gi, int64_t gj) {
        const int li = static_cast<int>(gi - int64_t{m_box.x0} * m_per_pixel);
        const int lj = static_cast<int>(gj - int64_t{m_box.y0} * m_per_pixel);
        HCRT_DCHECK(li >= 0 && li < m_lattice_w && lj >= 0 && lj < m_lattice_h);
        const size_t index = static_cast<size_t>(lj) * m_lattice_w + li;
        if (m_ts.lattice_done[index]) return m_ts.lattice[index];
        const uint64_t key = corner_key(gi, gj);
        const double step = 1.0 / m_per_pixel;
        double x = gi * step, y = gj * step;
        int i = li, j = lj;
        if (m_s.xy_jitter) {
            int64_t spacing = int64_t{1} << m_depth;
            while (spacing > 1 && ((gi % spacing) != 0 || (gj % spacing) != 0))
                spacing >>= 1;
            const double amplitude = spacing * step;
            x += (random01(m_s.seed, key, 0, kDimJitterX) - 0.5) * amplitude;
            y += (random01(m_s.seed, key, 0, kDimJitterY) - 0.5) * amplitude;
            i = j = -1;
        }
        m_ts.lattice[index] = sample(x, y, i, j, key);
        m_ts.lattice_done[index] = 1;
        return m_ts.lattice[index];
    }

    // Whether the largest difference between a cell's corners, channel by channel, exceeds
    // render.adaptive_threshold in the units of render.adaptive_measure: on a display, a
    // difference of 0.03 is about 8 of 255 steps at any brightness, so a dim scene subdivides
    // where a bright one would. (The sRGB curve rises at most 12.92 times as fast as its
    // argument, so a channel whose linear difference is that far below the threshold needs no
    // curve.)
    bool corners_differ(const Rgb& lo, const Rgb& hi) const {
        const double threshold = m_s.adaptive_threshold;
        if (m_s.adaptive_measure == AdaptiveMeasure::linear)
            return max_component(hi - lo) > threshold;
        for (int c = 0; c < 3; ++c) {
            if (12.93 * (hi[c] - lo[c]) <= threshold) continue;
            if (display_value(hi[c]) - display_value(lo[c]) > threshold) return true;
        }
        return false;
    }

    // Adaptive supersampling of the cell with corner (gi, gj) and side `size` lattice steps.
    Rgb cell_value(int level, int64_t gi, int64_t gj, int64_t size) {
        const Rgb c[4] = {corner_sample(gi, gj), corner_sample(gi + size, gj),
                          corner_sample(gi, gj + size), corner_sample(gi + size, gj + size)};
        if (level < m_depth) {
            const Rgb lo = glm::min(glm::min(c[0], c[1]), glm::min(c[2], c[3]));
            const Rgb hi = glm::max(glm::max(c[0], c[1]), glm::max(c[2], c[3]));
            if (corners_differ(lo, hi)) {
                ++m_ts.stats.subdivisions;
                const int64_t half = size / 2;
                return 0.25 * (cell_value(level + 1, gi, gj, half) +
                               cell_value(level + 1, gi + half, gj, half) +
                               cell_value(level + 1, gi, gj + half, half) +
                               cell_value(level + 1, gi + half, gj + half, half));
            }
        }
        return 0.25 * (c[0] + c[1] + c[2] + c[3]);
    }

    const RenderContext& m_ctx;
    ThreadState& m_ts;
    const RenderSettings& m_s;
    PixelRect m_box, m_crop;
    Image& m_image;
    const std::atomic<bool>* m_cancel;
    int m_depth = 0, m_grid = 1, m_per_pixel = 1;
    int m_lattice_w = 0, m_lattice_h = 0;
    ItemBufferBox m_ibb;
};

// The AOVs of one pixel: the surface seen through its centre.
void write_aovs(const RenderContext& ctx, int px, int py, float* out) {
    const Ray ray = ctx.camera.ray(px + 0.5, py + 0.5);
    const auto hit = ctx.caster.closest_hit(ray, 0.0, kInfinity);
    SurfaceHit s;
    if (!hit || !intersect_surface(ctx.scene, static_cast<int>(hit->polygon), ray, &s)) {
        for (int c = 0; c < kAovCount; ++c)
            out[c] = 0.0f;
        out[kAovDepth] = std::numeric_limits<float>::infinity();
        return;
    }
    const Vec3 n = glm::dot(s.normal, ray.dir) > 0.0 ? -s.normal : s.normal;
    const Polygon& poly = ctx.scene.polygons[s.polygon];
    const Rgb albedo = ctx.scene.materials[poly.material].diffuse;
    for (int c = 0; c < 3; ++c) {
        out[kAovPositionX + c] = static_cast<float>(s.position[c]);
        out[kAovNormalX + c] = static_cast<float>(n[c]);
        out[kAovAlbedoR + c] = static_cast<float>(albedo[c]);
    }
    out[kAovObjectId] = static_cast<float>(poly.object + 1);
    out[kAovPolygonId] = static_cast<float>(s.polygon + 1);
    out[kAovDepth] = static_cast<float>(s.t);  // the ray's forward component is 1: t is the depth
}

}  // namespace

int item_buffer_box_size(const RenderSettings& s) {
    // Keep a box's lattice (and its per-thread buffers) to about 1025 x 1025 points however
    // fine the sampling: the box shrinks instead.
    const int per_pixel = s.adaptive_depth > 0 ? (s.grid << s.adaptive_depth) : s.grid;
    return std::clamp(1024 / per_pixel, 1, s.box);
}

int bands_held(const PixelRect& crop, int box_size, int threads) {
    // Each thread holds at most one box, so this many bands keep every thread busy while the
    // first band waits for its last box.
    const int columns = (crop.x1 - 1) / box_size - crop.x0 / box_size + 1;
    return 2 + (std::max(threads, 1) + columns - 1) / std::max(columns, 1);
}

std::vector<std::string> image_channels(bool aovs) {
    std::vector<std::string> c = {"R", "G", "B"};
    if (aovs) c.insert(c.end(), std::begin(kAovNames), std::end(kAovNames));
    return c;
}

namespace {

// The crop the options ask for (the whole frame by default), clamped to the frame.
PixelRect frame_crop(const RenderOptions& options, int width, int height) {
    PixelRect crop = options.crop.value_or(PixelRect{0, 0, width, height});
    crop.x0 = std::clamp(crop.x0, 0, width);
    crop.x1 = std::clamp(crop.x1, crop.x0, width);
    crop.y0 = std::clamp(crop.y0, 0, height);
    crop.y1 = std::clamp(crop.y1, crop.y0, height);
    return crop;
}

// The render's threads taking boxes from the queue (or from another process) until none is
// left, beside a server that hands boxes to other processes; stops them all when one fails,
// is cancelled, or a progress callback says so.
class BoxRun {
  public:
    BoxRun(const RenderContext& ctx, const RenderOptions& options, const PixelRect& crop,
           BoxQueue& queue)
        : m_ctx(ctx), m_options(options), m_crop(crop), m_queue(queue) {
        queue.stop_on(options.cancel);
        if (options.progress) {
            queue.on_done([this](size_t done, size_t total) {
                if (!m_options.progress(double(done) / double(total))) m_cancelled = true;
                return !m_cancelled;
            });
        }
    }

    // Renders every box on `threads` threads of `arena`; throws what a thread or the server
    // threw, or RenderCancelled.
    void run(tbb::task_arena& arena, int threads);
    tbb::enumerable_thread_specific<ThreadState> states;

  private:
    void stop() {
        m_cancelled = true;
        m_queue.stop();
    }
    bool cancel_asked() const {
        return m_options.cancel && m_options.cancel->load(std::memory_order_relaxed);
    }
    long next_box();
    // The boxes one thread renders: it takes them in order until none is left.
    void render_boxes();

    const RenderContext& m_ctx;
    const RenderOptions& m_options;
    PixelRect m_crop;
    BoxQueue& m_queue;
    std::atomic<bool> m_cancelled{false};
    std::string m_server_error;
    tbb::enumerable_thread_specific<Image> m_scratch;
};

long BoxRun::next_box() {
    if (m_cancelled.load(std::memory_order_relaxed)) return -1;
    if (cancel_asked()) {
        stop();
        return -1;
    }
    return m_options.exchange ? m_options.exchange->next() : m_queue.take();
}

void BoxRun::render_boxes() {
    ThreadState& ts = states.local();
    for (long i = next_box(); i >= 0; i = next_box()) {
        Image& target = m_queue.target(static_cast<size_t>(i), m_scratch.local());
        const PixelRect box = m_queue.box(i), kept = m_queue.kept(i);
        BoxRenderer(m_ctx, ts, box, m_crop, target, m_options.cancel).render();
        if (cancel_asked()) {
            stop();
            break;
        }
        if (m_options.aovs) {
            for (int y = kept.y0; y < kept.y1; ++y) {
                for (int x = kept.x0; x < kept.x1; ++x)
                    write_aovs(m_ctx, x, y, target.at(x - target.x, y - target.y) + 3);
            }
        }
        if (m_options.exchange)
            m_options.exchange->done(static_cast<size_t>(i), target);
        else
            m_queue.done(static_cast<size_t>(i), target);
    }
}

void BoxRun::run(tbb::task_arena& arena, int threads) {
    // A server handing boxes to other processes runs beside the render's threads; one that
    // fails (a rank failed, or writing what it sent) stops the render here too.
    std::thread server;
    if (m_options.serve) {
        server = std::thread([&] {
            m_server_error = m_options.serve(m_queue);
            if (!m_server_error.empty()) stop();
        });
    }
    try {
        arena.execute([&] {
            // One task per thread, each taking boxes in order until none is left.
            tbb::parallel_for(0, threads, [&](int) {
                // A thread that fails stops the queue first: TBB waits for the other threads
                // before it passes the exception on, and they may wait in take() for a band
                // that the failed thread would have completed.
                try {
                    render_boxes();
                } catch (...) {
                    stop();
                    throw;
                }
            });
        });
    } catch (...) {
        m_queue.stop();
        if (server.joinable()) server.join();
        throw;
    }
    if (m_cancelled) m_queue.stop();
    if (server.joinable()) server.join();
    if (!m_server_error.empty()) throw std::runtime_error(m_server_error);
    if (m_cancelled || (m_options.cancel && m_options.cancel->load())) throw RenderCancelled();
}

}  // namespace

RenderResult render_image(const Scene& scene, const RenderOptions& options) {
    const Clock::time_point start = Clock::now();
    const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
    // More threads than cores is honoured (TBB otherwise caps its workers at the core count).
    std::optional<tbb::global_control> allow;
    if (threads > tbb::info::default_concurrency()) {
        allow.emplace(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads));
    }
    // The set-up (the radiosity pre-pass among it) runs on the render's threads too.
    tbb::task_arena arena(threads);
    std::unique_ptr<RenderContext> ctx;
    arena.execute([&] {
        ctx = make_render_context(
            scene, options.vsp,
            PrepassHooks{options.prepass_progress, options.cancel, options.prepass_part,
                         options.prepass_parts, options.prepass_share, options.prepass_restored,
                         options.prepass_save});
    });
    const PixelRect crop = frame_crop(options, scene.camera.width, scene.camera.height);
    // Boxes on the image's fixed grid, so that a crop renders exactly the full image's pixels.
    const int b = item_buffer_box_size(scene.render);
    const ImageDelivery delivery =
        options.exchange ? ImageDelivery::tiles : options.stream.delivery;
    BoxQueue queue(crop, scene.camera.width, scene.camera.height, b, image_channels(options.aovs),
                   delivery, bands_held(crop, b, threads + options.stream.threads_elsewhere),
                   options.stream.write);
    if (options.box_done) queue.on_box(options.box_done);
    if (options.stored_box) queue.restore_from(options.stored_box);
    BoxRun run(*ctx, options, crop, queue);
    run.run(arena, threads);

    RenderResult result;
    if (delivery == ImageDelivery::whole) result.image = std::move(queue.whole());
    for (const ThreadState& ts : run.states)
        result.stats += ts.stats;
    result.stats.threads = threads;
    if (ctx->radiosity) result.stats.radiosity = ctx->radiosity->stats();
    if (ctx->irradiance) result.stats.irradiance = ctx->irradiance->stats;
    result.stats.prepass_restored = options.prepass_restored != nullptr;
    if (ctx->shafts) {
        result.stats.shaft_cubes = ctx->shafts->entries();
        result.stats.shaft_bytes = ctx->shafts->bytes();
    }
    result.stats.wall_seconds = seconds_since(start);
    return result;
}

}  // namespace hcrt
