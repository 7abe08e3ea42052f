#include <doctest/doctest.h>

#include <cmath>

#include "core/random.h"

using namespace hcrt;

TEST_CASE("random01 is a pure function of its arguments and uniform") {
    // Its values are pinned: every image depends on them, so a change to the hash is a change
    // to every jittered image, and must be seen.
    CHECK(random01(7, key2(3, 4), 0, 1) == 0.40871432519508277);
    CHECK(random01(1, key2(0, 0), 0, 0) == 0.1871955846450376);
    CHECK(random01(7, key2(3, 4), 0, 1) != random01(7, key2(4, 3), 0, 1));
    CHECK(random01(7, key2(3, 4), 0, 1) != random01(7, key2(3, 4), 1, 1));
    CHECK(random01(7, key2(3, 4), 0, 1) != random01(7, key2(3, 4), 0, 2));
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
    // The standard errors are 0.29 / sqrt(n) = 0.0009 for the mean and 0.0014 for the share
    // below 0.25; the bounds are about 3.5 of them.
    CHECK(std::abs(sum / n - 0.5) < 0.003);
    CHECK(std::abs(low / double(n) - 0.25) < 0.005);
}
