#pragma once
// Portable SIMD vectors for the rasterizer's kernels.
//
// The kernels are written once, on GCC/Clang vector extensions of the native width of the
// instruction set the build targets (HCRT_ARCH): kLanes = 16 float/int32 lanes with AVX-512,
// 8 with AVX2, 4 with SSE2. (Wider-than-native vectors would be split by the compiler, and
// GCC 12 scalarizes some of their operations.) Only lane masks to bits, gathers and rounding
// need per-instruction-set code, here.

#include <bit>
#include <cstdint>
#include <cstring>

#include "raster/tile.h"

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace hcrt::simd {

#if defined(__AVX512F__)
inline constexpr int kLanes = 16;
#elif defined(__AVX2__)
inline constexpr int kLanes = 8;
#else
inline constexpr int kLanes = 4;
#endif

using vf = float __attribute__((vector_size(4 * kLanes)));
using vi = int32_t __attribute__((vector_size(4 * kLanes)));
using vu = uint32_t __attribute__((vector_size(4 * kLanes)));
using vh = uint16_t __attribute__((vector_size(4 * kLanes)));  // 2 kLanes halves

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

template <typename To, typename From>
inline To bits_as(const From& v) {
    static_assert(sizeof(To) == sizeof(From));
    To r;
    std::memcpy(&r, &v, sizeof r);
    return r;
}

// Bit l is set where lane l of `m` (all ones or all zeros per lane) is true.
inline uint32_t bitmask(vi m) {
#if defined(__AVX512F__)
    const __m512i v = bits_as<__m512i>(m);
    return _mm512_test_epi32_mask(v, v);
#elif defined(__AVX2__)
    return static_cast<uint32_t>(_mm256_movemask_ps(bits_as<__m256>(m)));
#elif defined(__SSE2__)
    return static_cast<uint32_t>(_mm_movemask_ps(bits_as<__m128>(m)));
#else
    uint32_t bits = 0;
    for (int l = 0; l < kLanes; ++l)
        bits |= (m[l] != 0 ? 1u : 0u) << l;
    return bits;
#endif
}

// Lane l = base[index[l]].
inline vf gather(const float* base, vi index) {
#if defined(__AVX512F__)
    return bits_as<vf>(
        _mm512_mask_i32gather_ps(_mm512_setzero_ps(), 0xFFFF, bits_as<__m512i>(index), base, 4));
#elif defined(__AVX2__)
    return bits_as<vf>(_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, bits_as<__m256i>(index),
                                                _mm256_castsi256_ps(_mm256_set1_epi32(-1)), 4));
#else
    vf r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = base[index[l]];
    return r;
#endif
}

inline vi gather(const uint32_t* base, vi index) {
#if defined(__AVX512F__)
    return bits_as<vi>(_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF,
                                                   bits_as<__m512i>(index), base, 4));
#elif defined(__AVX2__)
    return bits_as<vi>(
        _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(base),
                                    bits_as<__m256i>(index), _mm256_set1_epi32(-1), 4));
#else
    vi r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = static_cast<int32_t>(base[index[l]]);
    return r;
#endif
}

// A 64-entry table as vectors (lane l of t[k]: entry k kLanes + l), for lookups from
// registers (AVX-512: permutes of its four vectors; otherwise a gather from it).
struct Table64 {
    vi t[64 / kLanes];
};

// Lane l = table[index[l]] for a table of at most 64 entries (padded to 64): permutes across
// registers where the instruction set has them (AVX-512: two-register vpermt2d), else a
// gather.
inline vi lookup64(const Table64& table, vi index) {
#if defined(__AVX512F__)
    const __m512i i = bits_as<__m512i>(index);
    const vi lo = bits_as<vi>(
        _mm512_permutex2var_epi32(bits_as<__m512i>(table.t[0]), i, bits_as<__m512i>(table.t[1])));
    const vi hi = bits_as<vi>(
        _mm512_permutex2var_epi32(bits_as<__m512i>(table.t[2]), i, bits_as<__m512i>(table.t[3])));
    return (index & 32) != 0 ? hi : lo;
#else
    return gather(reinterpret_cast<const uint32_t*>(table.t), index);
#endif
}

// The same for a table in memory.
inline vi lookup64(const int32_t* table, vi index) {
#if defined(__AVX512F__)
    Table64 t;
    std::memcpy(t.t, table, sizeof t.t);
    return lookup64(t, index);
#else
    return gather(reinterpret_cast<const uint32_t*>(table), index);
#endif
}

inline vf lookup64(const float* table, vi index) {
#if defined(__AVX512F__)
    return bits_as<vf>(lookup64(reinterpret_cast<const int32_t*>(table), index));
#else
    return gather(table, index);
#endif
}

// Stores the lanes of v selected by `bits` contiguously at dst (AVX-512: vpcompressd into a
// register and a masked store of the first popcount(bits) lanes: the memory form of
// vpcompressd is microcoded on Zen, and slower).
inline void compress_store(int32_t* dst, uint32_t bits, vi v) {
#if defined(__AVX512F__)
    const __mmask16 first = static_cast<__mmask16>((1u << std::popcount(bits)) - 1);
    _mm512_mask_storeu_epi32(
        dst, first, _mm512_maskz_compress_epi32(static_cast<__mmask16>(bits), bits_as<__m512i>(v)));
#else
    for (; bits != 0; bits &= bits - 1)
        *dst++ = v[__builtin_ctz(bits)];
#endif
}
inline void compress_store(float* dst, uint32_t bits, vf v) {
    compress_store(reinterpret_cast<int32_t*>(dst), bits, bits_as<vi>(v));
}

// Stores the lanes of v selected by `bits` contiguously at dst, and may write anything to the
// rest of dst[0, kLanes): packed in a register and stored whole (with AVX-512 by vpcompressd
// into a register: its memory form is microcoded on Zen).
inline void compress_store_whole(int32_t* dst, uint32_t bits, vi v) {
#if defined(__AVX512F__)
    _mm512_storeu_si512(
        dst, _mm512_maskz_compress_epi32(static_cast<__mmask16>(bits), bits_as<__m512i>(v)));
#else
    vi packed{};
    int n = 0;
    for (; bits != 0; bits &= bits - 1)
        packed[n++] = v[__builtin_ctz(bits)];
    std::memcpy(dst, &packed, sizeof packed);
#endif
}
inline void compress_store_whole(float* dst, uint32_t bits, vf v) {
    compress_store_whole(reinterpret_cast<int32_t*>(dst), bits, bits_as<vi>(v));
}

// Lanes l = p[l], bytes widened to int32. (GCC 12 scalarizes __builtin_convertvector from a
// byte vector: about 190 instructions for 16 lanes, where this is one.)
inline vi load_u8(const uint8_t* p) {
#if defined(__AVX512F__)
    // (The maskz form: the plain one trips a false -Wmaybe-uninitialized in GCC 12.)
    return bits_as<vi>(
        _mm512_maskz_cvtepu8_epi32(0xFFFF, _mm_loadu_si128(reinterpret_cast<const __m128i*>(p))));
#elif defined(__AVX2__)
    return bits_as<vi>(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
#elif defined(__SSE2__)
    int32_t word;
    std::memcpy(&word, p, sizeof word);
    const __m128i zero = _mm_setzero_si128();
    const __m128i bytes = _mm_cvtsi32_si128(word);
    return bits_as<vi>(_mm_unpacklo_epi16(_mm_unpacklo_epi8(bytes, zero), zero));
#else
    vi r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = p[l];
    return r;
#endif
}

// Round to nearest, ties to even, exactly as std::lrint in the default rounding mode, for
// |v| < 2^22.
inline vi round_to_int(vf v) {
    const vf magic = vf{} + 12582912.0f;  // 1.5 * 2^23
    const vf r = (v + magic) - magic;
    return __builtin_convertvector(r, vi);
}

inline vi splat(int32_t v) {
    return vi{} + v;
}
inline vf splat(float v) {
    return vf{} + v;
}

inline vi lane_index() {
    vi r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = l;
    return r;
}

// Bits of the lanes of v that are >= 0.
inline uint32_t ge_zero_bits(vi v) {
#if defined(__AVX512F__)
    return _mm512_cmpge_epi32_mask(bits_as<__m512i>(v), _mm512_setzero_si512());
#else
    return bitmask(v >= 0);
#endif
}

// The depth test of one group held in registers: lanes in `cov` where z is nearer than the
// stored depth (or as near, with a smaller stored ID) take z and id. Returns the lanes written.
inline uint32_t depth_update_reg(uint32_t cov, vf z, vu id, vf& zb, vu& ib) {
#if defined(__AVX512F__)
    const __m512 zv = bits_as<__m512>(z), zbv = bits_as<__m512>(zb);
    const __m512i iv = bits_as<__m512i>(id), ibv = bits_as<__m512i>(ib);
    const __mmask16 c = static_cast<__mmask16>(cov);
    const __mmask16 nearer = _mm512_mask_cmp_ps_mask(c, zv, zbv, _CMP_GT_OQ);
    const __mmask16 tie =
        _mm512_mask_cmplt_epu32_mask(_mm512_mask_cmp_ps_mask(c, zv, zbv, _CMP_EQ_OQ), iv, ibv);
    const __mmask16 k = nearer | tie;
    zb = bits_as<vf>(_mm512_mask_blend_ps(k, zbv, zv));
    ib = bits_as<vu>(_mm512_mask_blend_epi32(k, ibv, iv));
    return k;
#else
    const vi lane_bit = splat(1) << lane_index();
    const vi covv = (splat(static_cast<int32_t>(cov)) & lane_bit) != 0;
    const vi m = covv & ((z > zb) | ((z == zb) & (id < ib)));
    zb = m ? z : zb;
    ib = m ? id : ib;
    return bitmask(m);
#endif
}

// depth_update_reg() on a group in memory. With AVX-512 only the written lanes are stored.
inline uint32_t depth_update(uint32_t cov, vf z, vu id, float* zp, uint32_t* ip) {
    vf zb;
    vu ib;
    std::memcpy(&zb, zp, sizeof zb);
    std::memcpy(&ib, ip, sizeof ib);
    const uint32_t k = depth_update_reg(cov, z, id, zb, ib);
#if defined(__AVX512F__)
    _mm512_mask_storeu_ps(zp, static_cast<__mmask16>(k), bits_as<__m512>(z));
    _mm512_mask_storeu_epi32(ip, static_cast<__mmask16>(k), bits_as<__m512i>(id));
#else
    std::memcpy(zp, &zb, sizeof zb);
    std::memcpy(ip, &ib, sizeof ib);
#endif
    return k;
}

// Tiles are kTileSize x kTileSize pixels, stored row by row; a tile is kGroups groups of kLanes
// consecutive pixels. Lane l of a group is column (l % kTileSize) and row (l / kTileSize) from
// the group's first pixel.
inline constexpr int kGroups = kTilePixels / kLanes;
inline vi lane_column() {
    vi r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = l % kTileSize;
    return r;
}
inline vi lane_row() {
    vi r;
    for (int l = 0; l < kLanes; ++l)
        r[l] = l / kTileSize;
    return r;
}
inline constexpr int group_column(int g) {
    return (g * kLanes) % kTileSize;
}
inline constexpr int group_row(int g) {
    return (g * kLanes) / kTileSize;
}

// A tile's row: kTileSize = 8 lanes, whatever the native width (two halves with SSE2).
using v8f = float __attribute__((vector_size(32)));
using v8i = int32_t __attribute__((vector_size(32)));
static_assert(kTileSize == 8);

// Bit l is set where lane l of `m` (all ones or all zeros per lane) is true.
inline uint32_t bitmask8(const v8i& m) {
#if defined(__AVX2__)
    return static_cast<uint32_t>(_mm256_movemask_ps(bits_as<__m256>(m)));
#elif defined(__SSE2__)
    __m128 lo, hi;
    std::memcpy(&lo, &m, sizeof lo);
    std::memcpy(&hi, reinterpret_cast<const char*>(&m) + sizeof lo, sizeof hi);
    return static_cast<uint32_t>(_mm_movemask_ps(lo) | (_mm_movemask_ps(hi) << 4));
#else
    uint32_t bits = 0;
    for (int l = 0; l < 8; ++l)
        bits |= (m[l] != 0 ? 1u : 0u) << l;
    return bits;
#endif
}

// Bit i set where pixel i of a tile's row (ids, depths: 8 stored pixels) sees an occluder of
// an emitter: a stored ID that is neither `back` (the emitter's back side's, which its front
// side's is with the side bit set) nor `none`, at a depth (1 / W) above `plane`.
inline uint32_t occluder_row_bits(const uint32_t* ids, const float* depths, uint32_t back,
                                  uint32_t none, float plane) {
    v8i id;
    v8f depth;
    std::memcpy(&id, ids, sizeof id);
    std::memcpy(&depth, depths, sizeof depth);
    const v8i occluder = ((id | 1) != static_cast<int32_t>(back)) &
                         (id != static_cast<int32_t>(none)) & (depth > plane);
    return bitmask8(occluder);
}

}  // namespace hcrt::simd
