/* welch.h - Welch's unequal-variance t-test between two sets of estimates
 * (e.g. the sigmas of ten MC runs against ten OA runs, Sec. 4.2, Table
 * 4.6), with the Welch-Satterthwaite degrees of freedom and a two-sided
 * p-value from GSL's t distribution. Pure: no I/O, no globals.
 *
 *   t = (m_a - m_b) / sqrt(v_a/n_a + v_b/n_b)
 *   dof = (v_a/n_a + v_b/n_b)^2 / ((v_a/n_a)^2/(n_a-1) + (v_b/n_b)^2/(n_b-1))
 *   p = 2 Q_t(|t|; dof)                                  (Welch 1947) */
#ifndef TS_WELCH_H
#define TS_WELCH_H

#include <stddef.h>
#include <cjson/cJSON.h>

typedef struct {
    size_t na, nb;
    double mean_a, mean_b, sd_a, sd_b;
    double se;        /* standard error of the difference */
    double t, dof, p; /* two-sided */
    double alpha;     /* 0.05 */
    int significant;  /* p < alpha */
    char sentence[256];
} welch_result;

/* From the two samples. TS_EINVAL if either has fewer than 2 values, a
 * value is not finite, or both variances are 0. */
int welch_test(const double *a, size_t na, const double *b, size_t nb,
               welch_result *r, char *err, size_t errlen);
/* From summaries (means, variances with n - 1, counts). */
int welch_test_summary(double mean_a, double var_a, size_t na, double mean_b,
                       double var_b, size_t nb, welch_result *r, char *err, size_t errlen);
/* Two-sided p of a t statistic on dof degrees of freedom. */
double welch_p_two_sided(double t, double dof);

/* kind "welch"; names label the samples (NULL: "A", "B"). */
cJSON *welch_json(const welch_result *r, const char *name_a, const char *name_b,
                  const char *response);

#endif
