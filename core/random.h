#pragma once
// Deterministic random numbers.
//
// Every random number in a render derives from (seed, where, index, dimension), never from the
// thread or from the order of work: the same scene and seed give bit-identical images at any
// thread count. `where` is a 64-bit key for the place being sampled (a lattice point of the
// image, a frustum pixel, ...), `index` the sample number there, `dimension` which of its
// random numbers (jitter x, jitter y, orientation, ...).

#include <cstdint>

namespace hcrt {

// A strong 64-bit mixer (SplitMix64 finaliser).
inline uint64_t mix64(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

inline uint64_t hash_combine(uint64_t h, uint64_t v) {
    return mix64(h ^ mix64(v));
}

// Key for a 2-D integer place, e.g. a lattice point (x, y) of the image plane.
inline uint64_t key2(int64_t x, int64_t y) {
    return hash_combine(static_cast<uint64_t>(x), static_cast<uint64_t>(y));
}

// A uniform double in [0, 1) from (seed, where, index, dimension); 53 random bits.
inline double random01(uint64_t seed, uint64_t where, uint64_t index, uint32_t dimension) {
    uint64_t h = hash_combine(hash_combine(hash_combine(seed, where), index), dimension);
    return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// A small sequential generator for tests and scene generators, seeded explicitly.
class Rng {
  public:
    explicit Rng(uint64_t seed) : m_state(mix64(seed)) {}
    uint64_t next_u64() {
        m_state += 0x9E3779B97F4A7C15ull;
        return mix64(m_state);
    }
    double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    int uniform_int(int lo, int hi_inclusive) {
        return lo + static_cast<int>(next_u64() % static_cast<uint64_t>(hi_inclusive - lo + 1));
    }

  private:
    uint64_t m_state;
};

}  // namespace hcrt
