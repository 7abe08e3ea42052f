// Delta form factor tables against docs/reference.md ("Hemi-cube delta form factors").

#include <doctest/doctest.h>

#include "render/direct/delta_form_factors.h"

using namespace hcrt;

namespace {

constexpr double kTopExact = 0.5541264240;  // (4/pi)(1/sqrt 2) atan(1/sqrt 2)
constexpr double kSideExact = 0.1114683940;

}  // namespace

TEST_CASE("centre-rule sums match the reference table") {
    struct Row {
        int n;
        double top, side, excess;
    };
    // docs/reference.md: "The pixel-centre rule overshoots by about 0.54/n^2".
    const Row rows[] = {{16, 0.55469602, 0.11185679, 2.12e-3},
                        {32, 0.55426888, 0.11156519, 5.30e-4},
                        {64, 0.55416204, 0.11149257, 1.32e-4},
                        {128, 0.55413533, 0.11147444, 3.31e-5}};
    for (const Row& r : rows) {
        CAPTURE(r.n);
        const DeltaFormFactors t = make_delta_form_factors(r.n, FormFactorRule::centre);
        CHECK(t.face_sum(0) == doctest::Approx(r.top).epsilon(2e-8));
        for (int f = 1; f < 5; ++f)
            CHECK(t.face_sum(f) == doctest::Approx(r.side).epsilon(2e-7));
        CHECK(t.total() - 1.0 == doctest::Approx(r.excess).epsilon(0.01));
    }
}

TEST_CASE("exact tables sum to one and each face to its exact share") {
    for (int n : {16, 32, 64, 128, 256}) {
        CAPTURE(n);
        const DeltaFormFactors t = make_delta_form_factors(n, FormFactorRule::exact);
        CHECK(std::abs(t.total() - 1.0) < 1e-12);
        CHECK(std::abs(t.face_sum(0) - kTopExact) < 1e-10);
        for (int f = 1; f < 5; ++f)
            CHECK(std::abs(t.face_sum(f) - kSideExact) < 1e-10);
        // The centre rule converges to the same faces as 1/n^2.
        const DeltaFormFactors c = make_delta_form_factors(n, FormFactorRule::centre);
        CHECK(std::abs(c.total() - 1.0) < 0.6 / (n * n));
        CHECK(c.total() > 1.0);
    }
}

TEST_CASE("exact per-pixel values") {
    const DeltaFormFactors e32 = make_delta_form_factors(32, FormFactorRule::exact);
    const DeltaFormFactors c32 = make_delta_form_factors(32, FormFactorRule::centre);
    // The pixel next to the axis (all four are equal by symmetry) and a corner pixel.
    for (int i : {15, 16}) {
        for (int j : {15, 16}) {
            CHECK(e32.at(0, i, j) == doctest::Approx(1.2369571754e-3).epsilon(1e-9));
            CHECK(c32.at(0, i, j) == doctest::Approx(1.2385551621e-3).epsilon(1e-9));
        }
    }
    CHECK(e32.at(0, 0, 0) == doctest::Approx(1.5029092616e-4).epsilon(1e-9));
    CHECK(c32.at(0, 31, 31) == doctest::Approx(1.5022582242e-4).epsilon(1e-9));
    const DeltaFormFactors e64 = make_delta_form_factors(64, FormFactorRule::exact);
    CHECK(e64.at(0, 32, 31) == doctest::Approx(3.1044529885e-4).epsilon(1e-9));
}

TEST_CASE("tables are symmetric and zero in the tile padding") {
    for (FormFactorRule rule : {FormFactorRule::exact, FormFactorRule::centre}) {
        const int n = 24;  // not a multiple of 8: the faces have padding
        const DeltaFormFactors t = make_delta_form_factors(n, rule);
        for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
                CHECK(t.at(0, i, j) == doctest::Approx(t.at(0, n - 1 - i, j)).epsilon(1e-13));
                CHECK(t.at(0, i, j) == doctest::Approx(t.at(0, j, i)).epsilon(1e-13));
                CHECK(t.at(0, i, j) > 0.0);
            }
        }
        for (int f = 1; f < 5; ++f) {
            for (int j = 0; j < n / 2; ++j) {
                for (int i = 0; i < n; ++i) {
                    CHECK(t.at(f, i, j) == t.at(1, i, j));
                    CHECK(t.at(f, i, j) == doctest::Approx(t.at(f, n - 1 - i, j)).epsilon(1e-13));
                }
            }
            // A side pixel sees more the higher it is (the cosine grows towards the top).
            CHECK(t.at(f, n / 2, 0) < t.at(f, n / 2, n / 2 - 1));
        }
        double padded = 0.0;
        for (int f = 0; f < 5; ++f) {
            for (double v : t.face[f])
                padded += v;
        }
        CHECK(padded == doctest::Approx(t.total()));
        // 24 x 12 pixels in whole tiles (3 x 2 of 8 x 8).
        const size_t tiles = static_cast<size_t>((24 + kTileMask) / kTileSize) *
                             static_cast<size_t>((12 + kTileMask) / kTileSize);
        CHECK(t.face[1].size() == tiles * kTilePixels);
    }
}
