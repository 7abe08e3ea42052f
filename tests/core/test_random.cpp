#include <doctest/doctest.h>

#include "core/random.h"

using namespace hcrt;

TEST_CASE("random01 is a pure function of its arguments and uniform") {
    CHECK(random01(7, key2(3, 4), 0, 1) == random01(7, key2(3, 4), 0, 1));
    CHECK(random01(7, key2(3, 4), 0, 1) != random01(7, key2(4, 3), 0, 1));
    CHECK(random01(7, key2(3, 4), 0, 1) != random01(8, key2(3, 4), 0, 1));
    double sum = 0.0;
    int low = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        const double u = random01(1, key2(i, 0), 0, 0);
        REQUIRE(u >= 0.0);
        REQUIRE(u < 1.0);
        sum += u;
        low += u < 0.25;
    }
    CHECK(sum / n == doctest::Approx(0.5).epsilon(0.01));
    CHECK(low / double(n) == doctest::Approx(0.25).epsilon(0.02));
}
