#pragma once
// Portable SIMD vectors for the rasterizer's kernels.
//
// The kernels are written once on GCC/Clang vector extensions of a fixed logical width (16
// int32 or float lanes, 8 int64 lanes); the compiler maps them to the instruction set the
// build targets (HCRT_ARCH): one zmm register with AVX-512, two ymm with AVX2, four xmm with
// SSE2. Only the conversion of a lane mask to a bit mask needs instruction-set code, below.

#include <cstdint>
#include <cstring>

#if defined(__AVX512F__) || defined(__AVX2__) || defined(__SSE2__)
#include <immintrin.h>
#endif

namespace hcrt::simd {

using i32x16 = int32_t __attribute__((vector_size(64)));
using f32x16 = float __attribute__((vector_size(64)));
using i64x8 = int64_t __attribute__((vector_size(64)));

// The instruction set the kernels were compiled for, for reports.
inline const char* instruction_set() {
#if defined(__AVX512F__)
    return "AVX-512";
#elif defined(__AVX2__)
    return "AVX2";
#elif defined(__SSE2__)
    return "SSE2";
#else
    return "scalar";
#endif
}

// Bit l is set where lane l of `m` (all ones or all zeros per lane) is true.
inline uint32_t bitmask(i32x16 m) {
#if defined(__AVX512F__)
    __m512i v;
    std::memcpy(&v, &m, sizeof v);
    return _mm512_test_epi32_mask(v, v);
#elif defined(__AVX2__)
    __m256i lo, hi;
    std::memcpy(&lo, &m, 32);
    std::memcpy(&hi, reinterpret_cast<const char*>(&m) + 32, 32);
    return static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(lo))) |
           (static_cast<uint32_t>(_mm256_movemask_ps(_mm256_castsi256_ps(hi))) << 8);
#else
    uint32_t bits = 0;
    for (int l = 0; l < 16; ++l)
        bits |= (m[l] != 0 ? 1u : 0u) << l;
    return bits;
#endif
}

inline uint32_t bitmask(i64x8 m) {
    uint32_t bits = 0;
    for (int l = 0; l < 8; ++l)
        bits |= (m[l] != 0 ? 1u : 0u) << l;
    return bits;
}

inline i32x16 splat(int32_t v) {
    return i32x16{} + v;
}
inline f32x16 splat(float v) {
    return f32x16{} + v;
}
inline i64x8 splat(int64_t v) {
    return i64x8{} + v;
}

// Lanes of the 8-wide rows of a tile: lane l is column l & 7 of row l >> 3.
inline constexpr i32x16 kLaneColumn = {0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7};
inline constexpr i32x16 kLaneRow = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1};
inline constexpr i64x8 kLaneColumn64 = {0, 1, 2, 3, 4, 5, 6, 7};

}  // namespace hcrt::simd
