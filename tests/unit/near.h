/* near.h - a double-precision closeness assertion for cmocka tests
 * (cmocka 1.1 only compares floats). Include after cmocka.h. */
#ifndef TS_TEST_NEAR_H
#define TS_TEST_NEAR_H

#include <math.h>

#define assert_near(a, b, tol)                                                   \
    do {                                                                         \
        double a_ = (a), b_ = (b), t_ = (tol);                                   \
        if (!(fabs(a_ - b_) <= t_))                                              \
            fail_msg("%s = %.17g, expected %s = %.17g within %g", #a, a_, #b, b_, \
                     t_);                                                        \
    } while (0)

#endif
