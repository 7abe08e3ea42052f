#pragma once
// The item-buffer boxes of a render, handed out in order, and their finished pixels gathered
// into what the output takes:
// - the whole image, held until the render ends (`ImageDelivery::whole`);
// - bands, one row of boxes at a time, delivered top to bottom as each is complete
//   (`bands`: scanline files);
// - boxes, delivered one by one in order as they finish (`tiles`: tiled files); a box done
//   before the boxes ahead of it is held until they are.
//
// A box is handed out only while it lies fewer than `max_bands` bands past the first band
// (or box) not yet delivered, so the pixels held are at most about `max_bands` bands,
// whatever the image's height. A render's threads take boxes here; so may a server that hands boxes
// to other processes (render/distributed/distributed.h), which delivers their pixels back.

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "core/image/image.h"
#include "render/output/pixel_rect.h"

namespace hcrt {

enum class ImageDelivery { whole, bands, tiles };

class BoxQueue {
  public:
    // `boxes`: row-major on the frame's box grid of `box_size`, covering `crop`. `deliver` is
    // called under the queue's lock with each band (bands) or box (tiles); its pixels are the
    // crop's part of it, placed in the frame by Image::x and y.
    BoxQueue(const PixelRect& crop, int width, int height, int box_size,
             std::vector<std::string> channels, ImageDelivery delivery, int max_bands,
             std::function<void(const Image&)> deliver);

    // The boxes of a queue made with these: row-major on the frame's grid, covering `crop`.
    static std::vector<PixelRect> frame_boxes(const PixelRect& crop, int width, int height,
                                              int box_size);

    size_t size() const { return m_boxes.size(); }
    size_t channel_count() const { return m_channels.size(); }
    const PixelRect& box(size_t i) const { return m_boxes[i]; }
    // The part of box i inside the crop.
    PixelRect kept(size_t i) const { return kept_part(m_boxes[i], m_crop); }
    // The part of `box` inside `crop`.
    static PixelRect kept_part(const PixelRect& box, const PixelRect& crop);

    // The next box, or -1 once every box is taken or the queue has stopped. With bands it
    // waits while the next box's band is too far ahead.
    long take();
    // The same without waiting: -1 with `must_wait` true where take() would wait.
    long try_take(bool& must_wait);

    // Where box i's pixels are written: pixel (x, y) of the frame at
    // at(x - image.x, y - image.y). The whole image, the box's band, or `scratch`, sized here.
    Image& target(size_t i, Image& scratch);
    // Box i is finished in `target` (what target() returned): delivers what it completes.
    void done(size_t i, const Image& target);
    // Box i was rendered elsewhere: its kept pixels, row by row, channels interleaved.
    void done_elsewhere(size_t i, const float* pixels);

    // Called under the lock after each box is done, with the boxes done and their total;
    // returning false stops the queue.
    void on_done(std::function<bool(size_t, size_t)> f) { m_on_done = std::move(f); }
    // Called under the lock as each box rendered here or elsewhere is done, before its pixels
    // are delivered, with its index and its kept pixels (row by row, channels interleaved)
    // and their count: a checkpoint keeps them. Not called for restore_from()'s boxes.
    void on_box(std::function<void(size_t, const float*, size_t)> f) { m_on_box = std::move(f); }
    // Boxes finished before (a checkpoint's): `stored(i)` gives box i's kept pixels, row by
    // row, channels interleaved, or null. take() and try_take() never hand such a box out:
    // they deliver its pixels in its turn instead, as done_elsewhere() does.
    void restore_from(std::function<const float*(size_t)> stored) { m_stored = std::move(stored); }

    // A flag that, once true, stops the queue as stop() does (a signal handler may set it).
    void stop_on(const std::atomic<bool>* flag) { m_stop_flag = flag; }

    // Wakes every waiting take(); from now on take() returns -1.
    void stop();
    bool all_done() const;
    bool stopped() const;
    // The whole image (ImageDelivery::whole), once every box is done.
    Image& whole() { return m_whole; }

  private:
    size_t band_of(size_t i) const { return i / m_boxes_per_band; }
    void open_band(size_t band);  // under the lock
    bool too_far_ahead() const;   // under the lock
    bool flagged() const { return m_stop_flag && m_stop_flag->load(std::memory_order_relaxed); }
    long take_next(bool wait, bool& must_wait);
    // Box i's kept pixels put in its target; the target.
    Image& place(size_t i, const float* pixels, Image& scratch);
    // Box i is done in `target`: delivers what it completes. `kept_pixels` (its kept pixels,
    // or null for a restored box) go to on_box().
    void finish(size_t i, const Image& target, const float* kept_pixels);

    PixelRect m_crop;
    int m_width, m_height;
    std::vector<PixelRect> m_boxes;
    size_t m_boxes_per_band = 1;
    std::vector<std::string> m_channels;
    ImageDelivery m_delivery;
    int m_max_bands;
    std::function<void(const Image&)> m_deliver;
    std::function<bool(size_t, size_t)> m_on_done;
    std::function<void(size_t, const float*, size_t)> m_on_box;
    std::function<const float*(size_t)> m_stored;
    const std::atomic<bool>* m_stop_flag = nullptr;

    mutable std::mutex m_mutex;
    std::condition_variable m_delivered;
    size_t m_next = 0;  // the next box to hand out
    size_t m_done = 0;
    bool m_stopped = false;
    Image m_whole;
    std::vector<Image> m_bands;             // bands: the open ones hold pixels
    std::vector<size_t> m_band_missing;     // bands: boxes not yet done
    size_t m_first_open_band = 0;           // bands: the first not yet delivered
    size_t m_next_tile = 0;                 // tiles: the next box to deliver
    std::map<size_t, Image> m_early_tiles;  // tiles: done before the boxes ahead of them
};

}  // namespace hcrt
