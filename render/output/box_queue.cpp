#include "render/output/box_queue.h"

#include <algorithm>
#include <chrono>
#include <cstring>

#include "core/check.h"

namespace hcrt {

std::vector<PixelRect> BoxQueue::frame_boxes(const PixelRect& crop, int width, int height,
                                             int box_size) {
    HCRT_CHECK_GE(box_size, 1);
    const int b = box_size;
    std::vector<PixelRect> boxes;
    for (int by = crop.y0 / b; by * b < crop.y1; ++by) {
        for (int bx = crop.x0 / b; bx * b < crop.x1; ++bx) {
            boxes.push_back(PixelRect{bx * b, by * b, std::min(width, bx * b + b),
                                      std::min(height, by * b + b)});
        }
    }
    return boxes;
}

BoxQueue::BoxQueue(const PixelRect& crop, int width, int height, int box_size,
                   std::vector<std::string> channels, ImageDelivery delivery, int max_bands,
                   std::function<void(const Image&)> deliver)
    : m_crop(crop),
      m_width(width),
      m_height(height),
      m_channels(std::move(channels)),
      m_delivery(delivery),
      m_max_bands(std::max(1, max_bands)),
      m_deliver(std::move(deliver)) {
    m_boxes = frame_boxes(crop, width, height, box_size);
    const size_t bands = m_boxes.empty() ? 0
                                         : size_t(m_boxes.back().y0 / box_size) -
                                               size_t(m_boxes.front().y0 / box_size) + 1;
    if (bands > 0) m_boxes_per_band = m_boxes.size() / bands;
    if (m_delivery == ImageDelivery::whole) {
        m_whole = make_image(crop.x1 - crop.x0, crop.y1 - crop.y0, m_channels);
        m_whole.x = crop.x0;
        m_whole.y = crop.y0;
        m_whole.full_width = width;
        m_whole.full_height = height;
    } else if (m_delivery == ImageDelivery::bands) {
        m_bands.resize(bands);
        m_band_missing.assign(bands, m_boxes_per_band);
    }
}

PixelRect BoxQueue::kept_part(const PixelRect& b, const PixelRect& crop) {
    return PixelRect{std::max(b.x0, crop.x0), std::max(b.y0, crop.y0), std::min(b.x1, crop.x1),
                     std::min(b.y1, crop.y1)};
}

void BoxQueue::open_band(size_t band) {
    Image& image = m_bands[band];
    if (!image.pixels.empty()) return;
    const PixelRect first = kept(band * m_boxes_per_band);
    image = make_image(m_crop.x1 - m_crop.x0, first.y1 - first.y0, m_channels);
    image.x = m_crop.x0;
    image.y = first.y0;
    image.full_width = m_width;
    image.full_height = m_height;
}

bool BoxQueue::too_far_ahead() const {
    const size_t window = static_cast<size_t>(m_max_bands);
    switch (m_delivery) {
        case ImageDelivery::whole:
            return false;
        case ImageDelivery::bands:
            return band_of(m_next) >= m_first_open_band + window;
        case ImageDelivery::tiles:
            return m_next >= m_next_tile + window * m_boxes_per_band;
    }
    return false;
}

long BoxQueue::take_next(bool wait, bool& must_wait) {
    for (;;) {
        long i = -1;
        {
            std::unique_lock<std::mutex> lock(m_mutex);
            must_wait = false;
            for (;;) {
                if (m_stopped || flagged() || m_next >= m_boxes.size()) return -1;
                if (!too_far_ahead()) break;
                if (!wait) {
                    must_wait = true;
                    return -1;
                }
                // Woken when a band or tile is delivered, or by stop(); the flag is looked at
                // now and then, as a signal handler cannot wake anyone.
                m_delivered.wait_for(lock, std::chrono::milliseconds(20));
            }
            if (m_delivery == ImageDelivery::bands) open_band(band_of(m_next));
            i = static_cast<long>(m_next++);
        }
        // A box finished before is delivered in its turn, not handed out.
        const float* stored = m_stored ? m_stored(static_cast<size_t>(i)) : nullptr;
        if (!stored) return i;
        Image scratch;
        finish(static_cast<size_t>(i), place(static_cast<size_t>(i), stored, scratch), nullptr);
    }
}

long BoxQueue::take() {
    bool must_wait = false;
    return take_next(true, must_wait);
}

long BoxQueue::try_take(bool& must_wait) {
    return take_next(false, must_wait);
}

Image& BoxQueue::target(size_t i, Image& scratch) {
    switch (m_delivery) {
        case ImageDelivery::whole:
            return m_whole;
        case ImageDelivery::bands:
            return m_bands[band_of(i)];
        case ImageDelivery::tiles:
            break;
    }
    const PixelRect k = kept(i);
    scratch.width = k.x1 - k.x0;
    scratch.height = k.y1 - k.y0;
    scratch.x = k.x0;
    scratch.y = k.y0;
    scratch.full_width = m_width;
    scratch.full_height = m_height;
    scratch.channels = m_channels;
    scratch.pixels.assign(static_cast<size_t>(scratch.width) * scratch.height * m_channels.size(),
                          0.0f);
    return scratch;
}

void BoxQueue::done(size_t i, const Image& target) {
    std::vector<float> kept_pixels;
    if (m_on_box) {
        const PixelRect k = kept(i);
        const size_t row = static_cast<size_t>(k.x1 - k.x0) * m_channels.size();
        kept_pixels.resize(row * static_cast<size_t>(k.y1 - k.y0));
        for (int y = k.y0; y < k.y1; ++y)
            std::memcpy(kept_pixels.data() + (y - k.y0) * row,
                        target.at(k.x0 - target.x, y - target.y), row * sizeof(float));
    }
    finish(i, target, m_on_box ? kept_pixels.data() : nullptr);
}

void BoxQueue::finish(size_t i, const Image& target, const float* kept_pixels) {
    bool wake = false;
    {
        std::unique_lock<std::mutex> lock(m_mutex);
        if (m_stopped) return;  // after a failed delivery nothing more is delivered
        ++m_done;
        // A delivery that throws (the file cannot be written) stops the queue before the lock
        // is let go, so no other box is delivered after it and every waiting take() ends.
        struct StopOnThrow {
            BoxQueue& queue;
            std::unique_lock<std::mutex>& lock;
            bool armed = true;
            ~StopOnThrow() {
                if (!armed) return;
                queue.m_stopped = true;
                lock.unlock();
                queue.m_delivered.notify_all();
            }
        } stop_on_throw{*this, lock};
        if (m_on_box && kept_pixels) {
            const PixelRect k = kept(i);
            m_on_box(i, kept_pixels, size_t(k.x1 - k.x0) * size_t(k.y1 - k.y0) * m_channels.size());
        }
        if (m_delivery == ImageDelivery::tiles) {
            // In order, so that the file's bytes do not depend on which box finished first.
            if (i != m_next_tile) {
                m_early_tiles.emplace(i, target);
            } else {
                m_deliver(target);
                ++m_next_tile;
                for (auto it = m_early_tiles.begin();
                     it != m_early_tiles.end() && it->first == m_next_tile;
                     it = m_early_tiles.erase(it), ++m_next_tile) {
                    m_deliver(it->second);
                }
                wake = true;
            }
        } else if (m_delivery == ImageDelivery::bands) {
            --m_band_missing[band_of(i)];
            while (m_first_open_band < m_bands.size() && m_band_missing[m_first_open_band] == 0) {
                m_deliver(m_bands[m_first_open_band]);
                m_bands[m_first_open_band] = Image();  // its memory goes back now
                ++m_first_open_band;
                wake = true;
            }
        }
        if (m_on_done && !m_on_done(m_done, m_boxes.size())) {
            m_stopped = true;
            wake = true;
        }
        stop_on_throw.armed = false;
    }
    if (wake) m_delivered.notify_all();
}

Image& BoxQueue::place(size_t i, const float* pixels, Image& scratch) {
    Image& image = target(i, scratch);
    const PixelRect k = kept(i);
    const size_t row = static_cast<size_t>(k.x1 - k.x0) * m_channels.size();
    for (int y = k.y0; y < k.y1; ++y) {
        std::memcpy(image.at(k.x0 - image.x, y - image.y), pixels + (y - k.y0) * row,
                    row * sizeof(float));
    }
    return image;
}

void BoxQueue::done_elsewhere(size_t i, const float* pixels) {
    Image scratch;
    finish(i, place(i, pixels, scratch), pixels);
}

void BoxQueue::stop() {
    {
        const std::lock_guard<std::mutex> lock(m_mutex);
        m_stopped = true;
    }
    m_delivered.notify_all();
}

bool BoxQueue::stopped() const {
    const std::lock_guard<std::mutex> lock(m_mutex);
    return m_stopped || flagged();
}

bool BoxQueue::all_done() const {
    const std::lock_guard<std::mutex> lock(m_mutex);
    return m_done == m_boxes.size();
}

}  // namespace hcrt
