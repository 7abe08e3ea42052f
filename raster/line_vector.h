#pragma once
// std::vector whose storage starts on a cache line (64 bytes).
//
// The rasterizer's buffers are read and written a 64-byte vector at a time. Vector-sized
// pieces of a buffer that starts off a line boundary each straddle two lines: every access
// becomes two, and a load right after a store of the same piece may wait for the store to
// reach the cache instead of taking its data forwarded (docs/benchmarks.md, "Figures behind
// choices in the kernels").

#include <cstddef>
#include <new>
#include <vector>

namespace hcrt {

template <typename T>
struct LineAllocator {
    using value_type = T;
    LineAllocator() = default;
    template <typename U>
    LineAllocator(const LineAllocator<U>&) {}
    T* allocate(size_t n) {
        return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{64}));
    }
    void deallocate(T* p, size_t) { ::operator delete (p, std::align_val_t{64}); }
    friend bool operator==(const LineAllocator&, const LineAllocator&) { return true; }
};

template <typename T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace hcrt
