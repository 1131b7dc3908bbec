/* Hostile-input harness for kingen's generated C, built with
 * -fsanitize=address,undefined (tests/test_sanitize.py): feeds every generated function
 * random and degenerate inputs (NaN, +-Inf, huge values, denormals, signed zeros,
 * singular configurations, non-orthonormal rotations, reflections, bad bottom rows) and
 * checks what comes back. Inputs and outputs live in exactly-sized heap blocks, so an
 * out-of-bounds access is an AddressSanitizer report.
 *
 * The model-specific part is kg_model.h (written by the test): the generated header,
 * joint limits and types, the reach, and one wrapper per function.
 *
 * Checks (a failure is counted in its category and the first few are printed):
 *   q functions (fkine, jacob0, ...): finite, not huge q -> finite outputs; fkine's
 *     rotation orthonormal and bottom row exact; fkine_jacob0 = (fkine, jacob0);
 *     manipulability >= 0; a NaN/Inf joint -> every output element of every q
 *     function NaN (manipulability NaN, not the 0 of a singularity).
 *   ikine / ikine_config / target_valid: NaN/Inf, non-orthonormal, huge targets ->
 *     0 solutions, every row NaN, target_valid 0 (not for huge), ikine_config nonzero and
 *     NaN; otherwise every row all-NaN or finite, a finite row reproduces the target
 *     through fkine and has wrapped angles, ikine_config agrees with ikine; a target made
 *     by fkine from q within the limits has a solution.
 *   ikine_nearest: valid -> finite, within the limits, reproduces the target, no farther
 *     from q_prev than a row of ikine within the limits; invalid -> NaN and no such row; a
 *     NaN q_prev -> invalid; a huge q_prev (1e300) solved within the limits or refused.
 *   ikine_num: invalid T, q0 or options -> KG_IK_INVALID_INPUT and NaN; otherwise q
 *     finite and within the limits, converged -> residual <= tol and the pose
 *     reproduced; a far target never converges; a position whose square overflows fails
 *     the one target test (target_valid's), so ikine_num calls it invalid too.
 *
 * Usage: sanitize [scale [printed]]   (scale multiplies the number of inputs, default 1;
 * printed: failures printed per category, default 5)
 * Output: "CAT <name> <inputs> <calls> <failures> <max residual>" per category, then
 * "TOTAL <inputs> <calls> <failures>".
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kg_model.h"

#define KG_PI 3.141592653589793
#define DENORM_MIN 4.9406564584124654e-324
static long max_printed = 5; /* failures printed per category (argv[2]) */

/* --- random numbers (xorshift64*, fixed seed: the run is reproducible) ----------- */

static unsigned long long rng_state = 0x9E3779B97F4A7C15ull;

static unsigned long long rng_next(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Dull;
}

static double urand(void) /* [0, 1) */
{
    return (double)(rng_next() >> 11) * (1.0 / 9007199254740992.0);
}

static double uniform(double a, double b)
{
    return a + (b - a) * urand();
}

static int irand(int n) /* 0 .. n-1 */
{
    return (int)(rng_next() % (unsigned long long)n);
}

#define PICK(arr) ((arr)[irand((int)(sizeof(arr) / sizeof((arr)[0])))])

static const double special_finite[] = {0.0, -0.0, KG_PI / 2, -KG_PI / 2, KG_PI, -KG_PI,
                                        2 * KG_PI, 1e-300, -1e-300, 1e-310, -1e-310,
                                        DENORM_MIN, -DENORM_MIN, DBL_MIN, DBL_EPSILON,
                                        1.0, -1.0, 1e6, -1e6};
static const double huge_vals[] = {1e300, -1e300, -1e308, 1e308, DBL_MAX, -DBL_MAX,
                                   1e154, -1e154, 1e200, 1e20, -1e20};
#if KG_HAVE_IKINE || KG_HAVE_IKINE_NUM
static const double tiny[] = {0.0, -0.0, 1e-310, -1e-310, DENORM_MIN, -DENORM_MIN,
                              DBL_MIN, -DBL_MIN, 1e-300};
/* Squares finite, a sum of two squares not: x*x + y*y overflows to +Inf. */
static const double overflow_vals[] = {1e154, -1e154, 1.2e154, -1.2e154, 9e153, -9e153};
#endif
#if KG_HAVE_IKINE
/* Huge, but not in the overflow window above. */
static const double huge_target[] = {1e300, -1e300, -1e308, 1e308, DBL_MAX, -DBL_MAX, 1e200,
                                     1e160, 1e20, -1e20};
static const double angle_special[] = {0.0, -0.0, KG_PI / 2, -KG_PI / 2, KG_PI, -KG_PI,
                                       1e-310, -1e-310, 1e-9, -1e-9};
#endif

static double nonfinite(void)
{
    switch (irand(3)) {
    case 0:
        return (double)NAN;
    case 1:
        return (double)INFINITY;
    default:
        return -(double)INFINITY;
    }
}

/* --- categories -------------------------------------------------------------------- */

struct category {
    const char *name;
    long inputs, calls, failures;
    double max_residual;
};

enum {
    C_Q_LIMITS, C_Q_WIDE, C_Q_SPECIAL, C_Q_HUGE, C_Q_NONFINITE,
    /* IK categories, in the order fuzz_ik cycles through them: the first 8 apply to
     * every target, the last 3 to poses only */
    C_IK_REACHABLE, C_IK_SINGULAR, C_IK_RANDOM, C_IK_TINY, C_IK_NONFINITE, C_IK_HUGE,
    C_IK_OVERFLOW, C_IK_BADCONFIG, C_IK_NONORTHO, C_IK_REFLECTION, C_IK_BOTTOM_ROW,
    C_NUM_INVALID_T, C_NUM_INVALID_Q0, C_NUM_INVALID_OPT, C_NUM_REACHABLE, C_NUM_RANDOM,
    C_NUM_HUGE,
    C_COUNT
};

static struct category cats[C_COUNT] = {
    [C_Q_LIMITS] = {"q-limits", 0, 0, 0, 0.0},
    [C_Q_WIDE] = {"q-wide", 0, 0, 0, 0.0},
    [C_Q_SPECIAL] = {"q-special", 0, 0, 0, 0.0},
    [C_Q_HUGE] = {"q-huge", 0, 0, 0, 0.0},
    [C_Q_NONFINITE] = {"q-nonfinite", 0, 0, 0, 0.0},
    [C_IK_REACHABLE] = {"ik-reachable", 0, 0, 0, 0.0},
    [C_IK_SINGULAR] = {"ik-singular", 0, 0, 0, 0.0},
    [C_IK_RANDOM] = {"ik-random", 0, 0, 0, 0.0},
    [C_IK_TINY] = {"ik-tiny", 0, 0, 0, 0.0},
    [C_IK_NONFINITE] = {"ik-nonfinite", 0, 0, 0, 0.0},
    [C_IK_HUGE] = {"ik-huge", 0, 0, 0, 0.0},
    [C_IK_OVERFLOW] = {"ik-overflow", 0, 0, 0, 0.0},
    [C_IK_BADCONFIG] = {"ik-bad-config", 0, 0, 0, 0.0},
    [C_IK_NONORTHO] = {"ik-nonorthonormal", 0, 0, 0, 0.0},
    [C_IK_REFLECTION] = {"ik-reflection", 0, 0, 0, 0.0},
    [C_IK_BOTTOM_ROW] = {"ik-bottom-row", 0, 0, 0, 0.0},
    [C_NUM_INVALID_T] = {"num-invalid-T", 0, 0, 0, 0.0},
    [C_NUM_INVALID_Q0] = {"num-invalid-q0", 0, 0, 0, 0.0},
    [C_NUM_INVALID_OPT] = {"num-invalid-options", 0, 0, 0, 0.0},
    [C_NUM_REACHABLE] = {"num-reachable", 0, 0, 0, 0.0},
    [C_NUM_RANDOM] = {"num-random", 0, 0, 0, 0.0},
    [C_NUM_HUGE] = {"num-huge", 0, 0, 0, 0.0},
};

static void fail(int cat, const char *what, const double *x, int n)
{
    int k;
    cats[cat].failures++;
    if (cats[cat].failures > max_printed) {
        return;
    }
    printf("FAIL %s: %s; input", cats[cat].name, what);
    for (k = 0; k < n; ++k) {
        printf(" %.17g", x[k]);
    }
    printf("\n");
}

static void residual(int cat, double r)
{
    if (r > cats[cat].max_residual) {
        cats[cat].max_residual = r;
    }
}

static double *alloc(int n)
{
    double *p = malloc((size_t)n * sizeof(double));
    if (p == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    return p;
}

static int all_finite(const double *x, int n)
{
    int k;
    for (k = 0; k < n; ++k) {
        if (!isfinite(x[k])) {
            return 0;
        }
    }
    return 1;
}

static int all_nan(const double *x, int n)
{
    int k;
    for (k = 0; k < n; ++k) {
        if (!isnan(x[k])) {
            return 0;
        }
    }
    return 1;
}

#if (defined(KG_FN_FKINE_JACOB0) && defined(KG_FN_JACOB0)) || KG_HAVE_IKINE_NUM
static double max_abs_diff(const double *a, const double *b, int n)
{
    double m = 0.0;
    int k;
    for (k = 0; k < n; ++k) {
        double d = fabs(a[k] - b[k]);
        if (!(d <= m)) {
            m = d; /* NaN propagates as NaN */
        }
    }
    return m;
}
#endif

/* --- configurations and poses ------------------------------------------------------ */

static void q_in_limits(double *q)
{
    int j;
    for (j = 0; j < KG_NQ; ++j) {
        q[j] = uniform(kg_qlo[j], kg_qhi[j]);
    }
}

#if KG_HAVE_IKINE
/* q within the limits with some joints at singular-prone values or the limits. */
static void q_singular(double *q)
{
    int j;
    q_in_limits(q);
    for (j = 0; j < KG_NQ; ++j) {
        if (irand(2) == 0) {
            double v = kg_revolute[j] ? PICK(angle_special) : 0.0;
            if (irand(4) == 0) {
                v = irand(2) ? kg_qlo[j] : kg_qhi[j];
            }
            if (v >= kg_qlo[j] && v <= kg_qhi[j]) {
                q[j] = v;
            }
        }
    }
}
#endif

#if KG_HAVE_IKINE || KG_HAVE_IKINE_NUM
/* A uniformly random rotation (from a unit quaternion) into the pose T. */
static void random_rotation(double *T)
{
#if KG_POSE_R == 4
    double a = uniform(-1, 1), b = uniform(-1, 1), c = uniform(-1, 1), d = uniform(-1, 1);
    double n = sqrt(a * a + b * b + c * c + d * d);
    if (n < 1e-3) {
        a = 1.0;
        b = c = d = 0.0;
        n = 1.0;
    }
    a /= n;
    b /= n;
    c /= n;
    d /= n;
    T[0] = a * a + b * b - c * c - d * d;
    T[1] = 2 * (b * c - a * d);
    T[2] = 2 * (b * d + a * c);
    T[4] = 2 * (b * c + a * d);
    T[5] = a * a - b * b + c * c - d * d;
    T[6] = 2 * (c * d - a * b);
    T[8] = 2 * (b * d - a * c);
    T[9] = 2 * (c * d + a * b);
    T[10] = a * a - b * b - c * c + d * d;
    T[12] = T[13] = T[14] = 0.0;
    T[15] = 1.0;
#else
    double t = uniform(-KG_PI, KG_PI);
    T[0] = cos(t);
    T[1] = -sin(t);
    T[3] = sin(t);
    T[4] = cos(t);
    T[6] = T[7] = 0.0;
    T[8] = 1.0;
#endif
}

/* Index of the k-th position entry of a pose. */
static int pos_index(int k)
{
    return KG_POSE_R * k + KG_POSE_R - 1;
}
#endif

#if KG_HAVE_IKINE
/* The IK's input from a pose: the flat pose, or the position. */
static void pose_to_target(const double *T, double *t)
{
    int k;
    if (KG_NT == KG_POSE_N) {
        memcpy(t, T, sizeof(double) * KG_POSE_N);
    } else {
        for (k = 0; k < KG_NT; ++k) {
            t[k] = T[pos_index(k)];
        }
    }
}

/* How far fkine(q) is from the IK target t (position, plus rotation if the IK
 * resolves the full orientation). */
static double target_error(const double *q, const double *t, double *Tbuf)
{
    double e = 0.0, d;
    int k, r, c;
    kg_fkine(q, Tbuf);
    for (k = 0; k < KG_POSE_R - 1; ++k) {
        if (KG_NT == KG_POSE_N) {
            d = fabs(Tbuf[pos_index(k)] - t[pos_index(k)]);
        } else if (k < KG_NT) {
            d = fabs(Tbuf[pos_index(k)] - t[k]);
        } else {
            d = 0.0;
        }
        e = d > e || isnan(d) ? d : e;
    }
    if (KG_NT == KG_POSE_N && KG_IK_ROTATION) {
        for (r = 0; r < KG_POSE_R - 1; ++r) {
            for (c = 0; c < KG_POSE_R - 1; ++c) {
                d = fabs(Tbuf[KG_POSE_R * r + c] - t[KG_POSE_R * r + c]);
                e = d > e || isnan(d) ? d : e;
            }
        }
    }
    return e;
}
#endif

/* --- q functions ------------------------------------------------------------------- */

static void check_fkine_shape(int cat, const double *q, const double *T)
{
    int r, c, k;
    double worst = 0.0;
    for (r = 0; r < KG_POSE_R - 1; ++r) {
        for (c = 0; c < KG_POSE_R - 1; ++c) {
            double dot = 0.0;
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                dot += T[KG_POSE_R * k + r] * T[KG_POSE_R * k + c];
            }
            dot = fabs(dot - (r == c ? 1.0 : 0.0));
            worst = dot > worst ? dot : worst;
        }
    }
    if (!(worst <= 1e-12)) {
        fail(cat, "fkine rotation not orthonormal", q, KG_NQ);
    }
    for (c = 0; c < KG_POSE_R; ++c) {
        if (T[KG_POSE_R * (KG_POSE_R - 1) + c] != (c == KG_POSE_R - 1 ? 1.0 : 0.0)) {
            fail(cat, "fkine bottom row not [0 .. 0 1]", q, KG_NQ);
            break;
        }
    }
}

static void run_q(int cat, const double *qsrc, double *q, double **outs, long *calls)
{
    int f, k;
    int finite_in = all_finite(qsrc, KG_NQ), huge = 0;
    for (k = 0; k < KG_NQ; ++k) {
        huge = huge || fabs(qsrc[k]) > 1e6;
    }
    cats[cat].inputs++;
    for (f = 0; f < KG_NQFN; ++f) {
        memcpy(q, qsrc, sizeof(double) * KG_NQ);
        kg_qfns[f].call(q, outs[f]);
        ++*calls;
        cats[cat].calls++;
        if (memcmp(q, qsrc, sizeof(double) * KG_NQ) != 0) {
            fail(cat, "input q modified", qsrc, KG_NQ);
        }
        if (finite_in && !huge && !all_finite(outs[f], kg_qfns[f].nout)) {
            fail(cat, kg_qfns[f].name, qsrc, KG_NQ);
        }
        if (strncmp(kg_qfns[f].name, "manipulability", 14) == 0 && outs[f][0] < 0.0) {
            fail(cat, "negative manipulability", qsrc, KG_NQ);
        }
    }
    if (finite_in && !huge) {
        check_fkine_shape(cat, qsrc, outs[KG_FN_FKINE]);
#if defined(KG_FN_FKINE_JACOB0) && defined(KG_FN_JACOB0)
        {
            double e = max_abs_diff(outs[KG_FN_FKINE_JACOB0], outs[KG_FN_FKINE], KG_POSE_N);
            double e2 = max_abs_diff(outs[KG_FN_FKINE_JACOB0] + KG_POSE_N, outs[KG_FN_JACOB0],
                                     kg_qfns[KG_FN_JACOB0].nout);
            double scale = 1.0;
            for (k = 0; k < KG_NQ; ++k) {
                scale = fabs(qsrc[k]) > scale ? fabs(qsrc[k]) : scale;
            }
            e = e2 > e ? e2 : e;
            if (!(e <= 1e-12 * scale * (1.0 + KG_REACH))) {
                fail(cat, "fkine_jacob0 differs from fkine, jacob0", qsrc, KG_NQ);
            }
        }
#endif
    }
    for (f = 0; f < KG_NQFN && !finite_in; ++f) {
        if (!all_nan(outs[f], kg_qfns[f].nout)) { /* manipulability: its one value */
            fail(cat, "a NaN/Inf joint leaves an output element not NaN", qsrc, KG_NQ);
        }
    }
}

static long fuzz_q(long n)
{
    double *qsrc = alloc(KG_NQ), *q = alloc(KG_NQ);
    double *outs[KG_NQFN];
    long i, calls = 0;
    int f, j, cat;
    for (f = 0; f < KG_NQFN; ++f) {
        outs[f] = alloc(kg_qfns[f].nout);
    }
    for (i = 0; i < n; ++i) {
        cat = C_Q_LIMITS + (int)(i % 5);
        switch (cat) {
        case C_Q_LIMITS:
            q_in_limits(qsrc);
            break;
        case C_Q_WIDE:
            for (j = 0; j < KG_NQ; ++j) {
                qsrc[j] = uniform(-1e3, 1e3);
            }
            break;
        case C_Q_SPECIAL:
            for (j = 0; j < KG_NQ; ++j) {
                qsrc[j] = irand(3) ? PICK(special_finite) : uniform(-4.0, 4.0);
            }
            break;
        case C_Q_HUGE:
            q_in_limits(qsrc);
            qsrc[irand(KG_NQ)] = PICK(huge_vals);
            for (j = 0; j < KG_NQ; ++j) {
                if (irand(3) == 0) {
                    qsrc[j] = PICK(huge_vals);
                }
            }
            break;
        default:
            q_in_limits(qsrc);
            qsrc[irand(KG_NQ)] = nonfinite();
            for (j = 0; j < KG_NQ; ++j) {
                if (irand(4) == 0) {
                    qsrc[j] = irand(2) ? nonfinite() : PICK(huge_vals);
                }
            }
            break;
        }
        run_q(cat, qsrc, q, outs, &calls);
    }
    for (f = 0; f < KG_NQFN; ++f) {
        free(outs[f]);
    }
    free(qsrc);
    free(q);
    return calls;
}

/* --- closed-form IK ---------------------------------------------------------------- */

#if KG_HAVE_IKINE
/* Expectation for a target: */
enum { EXPECT_ANY, EXPECT_SOLUTION, EXPECT_INVALID, EXPECT_UNREACHABLE };

/* An arm with a prismatic joint reaches arbitrarily far with that joint beyond its limits
 * (the closed-form IK does not apply limits): a "huge" target is unreachable for it only
 * within the limits. */
static int has_prismatic(void)
{
    int j;
    for (j = 0; j < KG_NQ; ++j) {
        if (!kg_revolute[j]) {
            return 1;
        }
    }
    return 0;
}

/* ikine_nearest from three q_prev: a row of ikine moved by +-2 pi on every revolute joint
   (or zeros), huge, and NaN. Valid -> finite, within the limits, reproduces the target and
   no farther from q_prev than a row of ikine that is within the limits as it is; invalid ->
   all NaN, and (first q_prev) then no row of ikine within the limits; a NaN q_prev ->
   invalid; a huge one may be refused (unlimited joints), never answered wrongly. */
static void run_nearest(int cat, const double *tsrc, double *t, const double *qall, double *qn,
                        double *Tbuf, double tol, long *calls)
{
    double *qp = malloc(sizeof(double) * KG_NQ);
    int k, j, p, ret, inside = -1;
    for (k = 0; k < KG_NSOL && inside < 0; ++k) {
        if (all_finite(qall + k * KG_NQ, KG_NQ) && kg_within_limits(qall + k * KG_NQ)) {
            inside = k;
        }
    }
    for (p = 0; p < 3; ++p) {
        double dn = 0.0, di = 0.0;
        for (j = 0; j < KG_NQ; ++j) {
            double base = inside >= 0 ? qall[inside * KG_NQ + j] : 0.0;
            qp[j] = p == 0 ? base + (kg_revolute[j] ? (j % 2 ? 2.0 : -2.0) * KG_PI : 0.0)
                  : p == 1 ? 1e300 : (double)NAN;
        }
        ret = kg_ikine_nearest(t, qp, qn);
        ++*calls;
        cats[cat].calls++;
        if (ret == 0) {
            if (!all_finite(qn, KG_NQ) || !kg_within_limits(qn)) {
                fail(cat, "a valid ikine_nearest is not finite within the limits", tsrc, KG_NT);
            } else if (!(target_error(qn, tsrc, Tbuf) <= tol)) {
                fail(cat, "a valid ikine_nearest does not reproduce the target", tsrc, KG_NT);
            }
            if (p == 2) {
                fail(cat, "ikine_nearest accepts a NaN q_prev", tsrc, KG_NT);
            }
            if (p == 0 && inside >= 0) {
                for (j = 0; j < KG_NQ; ++j) {
                    dn += (qn[j] - qp[j]) * (qn[j] - qp[j]);
                    di += (qall[inside * KG_NQ + j] - qp[j]) * (qall[inside * KG_NQ + j] - qp[j]);
                }
                if (!(dn <= di * (1.0 + 1e-12) + 1e-18)) {
                    fail(cat, "ikine_nearest farther from q_prev than a row of ikine", tsrc, KG_NT);
                }
            }
        } else {
            if (!all_nan(qn, KG_NQ)) {
                fail(cat, "ikine_nearest invalid but not NaN", tsrc, KG_NT);
            }
            if (p == 0 && inside >= 0) {
                fail(cat, "ikine_nearest misses a solution within the limits", tsrc, KG_NT);
            }
        }
        if (memcmp(t, tsrc, sizeof(double) * KG_NT) != 0) {
            fail(cat, "target modified", tsrc, KG_NT);
        }
    }
    free(qp);
}

static void run_ik(int cat, const double *tsrc, int expect, double *t, double *qall, double *qc,
                   double *Tbuf, long *calls)
{
    int n, k, j, valid, ret, count = 0, beyond = 0;
    unsigned config;
    double tmax = 0.0, tol_pos, tol = 1e-9;
    for (k = 0; k < KG_POSE_R - 1; ++k) {
        double v = fabs(KG_NT == KG_POSE_N ? tsrc[pos_index(k)] : (k < KG_NT ? tsrc[k] : 0.0));
        tmax = v > tmax ? v : tmax;
    }
    tol_pos = 1e-9 * (1.0 + KG_REACH) + 1e-12 * tmax; /* rounding of a far target */
    cats[cat].inputs++;
    memcpy(t, tsrc, sizeof(double) * KG_NT);
    valid = kg_target_valid(t);
    n = kg_ikine(t, qall);
    *calls += 2;
    cats[cat].calls += 2;
    if (memcmp(t, tsrc, sizeof(double) * KG_NT) != 0) {
        fail(cat, "target modified", tsrc, KG_NT);
    }
    if (expect == EXPECT_INVALID && valid) {
        fail(cat, "target_valid accepts an invalid target", tsrc, KG_NT);
    }
    for (k = 0; k < KG_NSOL; ++k) {
        const double *row = qall + k * KG_NQ;
        if (all_finite(row, KG_NQ)) {
            double e = target_error(row, tsrc, Tbuf);
            ++count;
            residual(cat, e);
            if (!(e <= (KG_NT == KG_POSE_N && KG_IK_ROTATION ? tol_pos + tol : tol_pos))) {
                fail(cat, "a valid ikine row does not reproduce the target", tsrc, KG_NT);
            }
            for (j = 0; j < KG_NQ; ++j) {
                if (kg_revolute[j] && !(fabs(row[j]) <= KG_PI + 1e-12)) {
                    fail(cat, "ikine angle not wrapped to (-pi, pi]", tsrc, KG_NT);
                    break;
                }
            }
            beyond += !kg_within_limits(row);
        } else if (!all_nan(row, KG_NQ)) {
            fail(cat, "ikine row neither finite nor all NaN", tsrc, KG_NT);
        }
    }
    if (n != count) {
        fail(cat, "ikine count differs from its finite rows", tsrc, KG_NT);
    }
    if (expect == EXPECT_INVALID && n != 0) {
        fail(cat, "ikine returns solutions for an invalid target", tsrc, KG_NT);
    }
    if (expect == EXPECT_UNREACHABLE && n != 0 && !(has_prismatic() && beyond == n)) {
        fail(cat, "ikine returns solutions within the limits for an unreachable target", tsrc,
             KG_NT);
    }
    if (expect == EXPECT_SOLUTION && n == 0) {
        fail(cat, "ikine finds no solution for a reachable target", tsrc, KG_NT);
    }
    if (!valid && n != 0) {
        fail(cat, "ikine solves a target target_valid rejects", tsrc, KG_NT);
    }
    for (config = 0; config < (unsigned)KG_NSOL; ++config) {
        ret = kg_ikine_config(t, config, qc);
        ++*calls;
        cats[cat].calls++;
        if (ret == 0) {
            double e = target_error(qc, tsrc, Tbuf);
            residual(cat, e);
            if (!all_finite(qc, KG_NQ) ||
                !(e <= (KG_NT == KG_POSE_N && KG_IK_ROTATION ? tol_pos + tol : tol_pos))) {
                fail(cat, "a valid ikine_config does not reproduce the target", tsrc, KG_NT);
            }
            if (expect == EXPECT_INVALID) {
                fail(cat, "ikine_config accepts an invalid target", tsrc, KG_NT);
            }
        } else if (!all_nan(qc, KG_NQ)) {
            fail(cat, "ikine_config invalid but not NaN", tsrc, KG_NT);
        }
        if ((ret == 0) != all_finite(qall + config * KG_NQ, KG_NQ)) {
            fail(cat, "ikine_config and ikine disagree on validity", tsrc, KG_NT);
        }
    }
    run_nearest(cat, tsrc, t, qall, qc, Tbuf, tol_pos + tol, calls);
}

static void make_reachable(const double *q, double *T, double *t)
{
    kg_fkine(q, T);
    pose_to_target(T, t);
}

static long fuzz_ik(long n)
{
    double *q = alloc(KG_NQ), *T = alloc(KG_POSE_N), *tsrc = alloc(KG_NT);
    double *t = alloc(KG_NT), *qall = alloc(KG_NSOL * KG_NQ), *qc = alloc(KG_NQ);
    double *Tbuf = alloc(KG_POSE_N);
    long i, calls = 0;
    int k, cat, expect;
    const int ncat = KG_NT == KG_POSE_N ? 11 : 8;
    for (i = 0; i < n; ++i) {
        cat = C_IK_REACHABLE + (int)(i % ncat);
        expect = EXPECT_ANY;
        q_in_limits(q);
        make_reachable(q, T, tsrc);
        switch (cat) {
        case C_IK_REACHABLE:
            expect = EXPECT_SOLUTION;
            break;
        case C_IK_SINGULAR:
            q_singular(q);
            make_reachable(q, T, tsrc);
            expect = EXPECT_SOLUTION;
            break;
        case C_IK_RANDOM:
            random_rotation(T);
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                T[pos_index(k)] = uniform(-2.0, 2.0) * KG_REACH;
            }
            pose_to_target(T, tsrc);
            break;
        case C_IK_TINY:
            if (irand(2)) {
                random_rotation(T);
            }
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                T[pos_index(k)] = PICK(tiny);
            }
            pose_to_target(T, tsrc);
            break;
        case C_IK_NONFINITE:
            for (k = 0; k < KG_NT; ++k) {
                if (irand(5) == 0) {
                    tsrc[k] = nonfinite();
                }
            }
            tsrc[irand(KG_NT)] = nonfinite();
            expect = EXPECT_INVALID;
            break;
        case C_IK_HUGE:
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                if (irand(2) || k == 0) {
                    T[pos_index(k)] = PICK(huge_target);
                }
            }
            pose_to_target(T, tsrc);
            expect = EXPECT_UNREACHABLE;
            break;
        case C_IK_OVERFLOW:
            for (k = 0; k < KG_POSE_R - 1 && k < KG_NT; ++k) {
                if (k < 2 || irand(2)) {
                    T[pos_index(k)] = PICK(overflow_vals);
                }
            }
            pose_to_target(T, tsrc);
            expect = EXPECT_UNREACHABLE;
            break;
        case C_IK_BADCONFIG:
            break; /* below: configurations out of range */
        case C_IK_NONORTHO: {
            int r = irand(KG_POSE_R - 1), c = irand(KG_POSE_R - 1), kind = irand(6);
            static const double deltas[] = {1e-8, -1e-8, 1e-6, 1e-3, 0.1, 1.0, 1e10, 1e300,
                                            -1e308, DBL_MAX};
            static const double scales[] = {0.0, -0.0, 0.5, 1.0 + 1e-8, 2.0, 1e300, 1e-310};
            if (kind <= 2) {
                T[KG_POSE_R * r + c] += PICK(deltas);
            } else if (kind == 3) {
                double s = PICK(scales);
                for (r = 0; r < KG_POSE_R - 1; ++r) {
                    for (c = 0; c < KG_POSE_R - 1; ++c) {
                        T[KG_POSE_R * r + c] *= s;
                    }
                }
            } else if (kind == 4) {
                for (r = 0; r < KG_POSE_R - 1; ++r) {
                    for (c = 0; c < KG_POSE_R - 1; ++c) {
                        T[KG_POSE_R * r + c] = uniform(-1.0, 1.0);
                    }
                }
            } else {
                for (r = 0; r < KG_POSE_R - 1; ++r) { /* two equal columns */
                    T[KG_POSE_R * r + 1] = T[KG_POSE_R * r];
                }
            }
            pose_to_target(T, tsrc);
            expect = EXPECT_INVALID;
            break;
        }
        case C_IK_REFLECTION:
            /* orthonormal but det = -1: not a rotation */
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                T[KG_POSE_R * k + KG_POSE_R - 2] = -T[KG_POSE_R * k + KG_POSE_R - 2];
            }
            pose_to_target(T, tsrc);
            expect = EXPECT_INVALID;
            break;
        default: /* C_IK_BOTTOM_ROW: not a homogeneous transform */
            k = irand(KG_POSE_R);
            T[KG_POSE_R * (KG_POSE_R - 1) + k] += irand(2) ? 0.5 : -2.0;
            pose_to_target(T, tsrc);
            expect = EXPECT_INVALID;
            break;
        }
        if (cat == C_IK_BADCONFIG) {
            static const unsigned bad[] = {(unsigned)KG_NSOL, (unsigned)KG_NSOL + 1u, 64u,
                                           0x80000000u, 0xFFFFFFFFu};
            unsigned b;
            cats[cat].inputs++;
            for (b = 0; b < sizeof bad / sizeof bad[0]; ++b) {
                int ret = kg_ikine_config(tsrc, bad[b], qc);
                ++calls;
                cats[cat].calls++;
                if (ret == 0 || !all_nan(qc, KG_NQ)) {
                    fail(cat, "ikine_config accepts a configuration out of range", tsrc, KG_NT);
                }
            }
            continue;
        }
        run_ik(cat, tsrc, expect, t, qall, qc, Tbuf, &calls);
    }
    free(q);
    free(T);
    free(tsrc);
    free(t);
    free(qall);
    free(qc);
    free(Tbuf);
    return calls;
}
#endif

/* --- numerical IK ------------------------------------------------------------------ */

#if KG_HAVE_IKINE_NUM
static void small_budget(kg_ik_options *o)
{
    kg_ikine_num_defaults(o);
    o->max_iter = 25;
    o->max_restarts = 1;
    o->seed = (unsigned long)rng_next();
}

/* A task weight the model uses (planar: tx ty rz = [0] [1] [5]). */
static int mask_index(void)
{
    static const int planar[3] = {0, 1, 5};
    return KG_POSE_R == 3 ? planar[irand(3)] : irand(6);
}

static void run_num(int cat, const double *T, const double *q0, const kg_ik_options *o,
                    int expect_invalid, double *q, double *Tbuf, long *calls)
{
    double res = -1.0;
    int status, j;
    cats[cat].inputs++;
    status = kg_ikine_num(T, q0, o, q, &res);
    ++*calls;
    cats[cat].calls++;
    if (expect_invalid) {
        if (status != KG_IK_INVALID_INPUT || !all_nan(q, KG_NQ)) {
            fail(cat, "ikine_num accepts invalid input", T, KG_POSE_N);
        }
        return;
    }
    if (status == KG_IK_INVALID_INPUT) {
        fail(cat, "ikine_num rejects valid input", T, KG_POSE_N);
        return;
    }
    if (status < 0 || status > 3) {
        fail(cat, "ikine_num status out of range", T, KG_POSE_N);
    }
    if (!all_finite(q, KG_NQ)) {
        fail(cat, "ikine_num q not finite", T, KG_POSE_N);
        return;
    }
    for (j = 0; j < KG_NQ; ++j) {
        if (!(q[j] >= kg_qlo[j] - 1e-12 && q[j] <= kg_qhi[j] + 1e-12)) {
            fail(cat, "ikine_num q outside the limits", T, KG_POSE_N);
            break;
        }
    }
    if (cat == C_NUM_HUGE && status == KG_IK_CONVERGED) {
        fail(cat, "ikine_num converges on an unreachable target", T, KG_POSE_N);
    }
    if (status == KG_IK_CONVERGED) {
        double tol = o != NULL ? o->tol : 1e-12, e;
        kg_fkine(q, Tbuf);
        e = max_abs_diff(Tbuf, T, KG_POSE_N);
        residual(cat, e);
        if (!(res <= tol) || !(e <= 1e-9 * (1.0 + KG_REACH))) {
            fail(cat, "ikine_num converged but does not reproduce the target", T, KG_POSE_N);
        }
    }
}

static long fuzz_num(long n)
{
    double *T = alloc(KG_POSE_N), *q0 = alloc(KG_NQ), *q = alloc(KG_NQ);
    double *Tbuf = alloc(KG_POSE_N);
    kg_ik_options o;
    long i, calls = 0;
    int cat, k, r, c;
    for (i = 0; i < n; ++i) {
        cat = C_NUM_INVALID_T + (int)(i % 6);
        q_in_limits(q0);
        kg_fkine(q0, T);
        q_in_limits(q0);
        small_budget(&o);
        switch (cat) {
        case C_NUM_INVALID_T:
            switch (irand(5)) {
            case 0:
                T[irand(KG_POSE_N)] = nonfinite();
                break;
            case 1:
                r = irand(KG_POSE_R - 1);
                c = irand(KG_POSE_R - 1);
                T[KG_POSE_R * r + c] += irand(2) ? 1e-3 : PICK(huge_vals);
                break;
            case 2: /* reflection */
                for (k = 0; k < KG_POSE_R - 1; ++k) {
                    T[KG_POSE_R * k] = -T[KG_POSE_R * k];
                }
                break;
            case 3: /* bottom row */
                T[KG_POSE_R * (KG_POSE_R - 1) + irand(KG_POSE_R)] += 0.5;
                break;
            default:
                for (k = 0; k < KG_POSE_N; ++k) {
                    T[k] = irand(2) ? PICK(tiny) : (double)NAN;
                }
                break;
            }
            run_num(cat, T, irand(2) ? q0 : NULL, irand(2) ? &o : NULL, 1, q, Tbuf, &calls);
            break;
        case C_NUM_INVALID_Q0:
            q0[irand(KG_NQ)] = nonfinite();
            run_num(cat, T, q0, &o, 1, q, Tbuf, &calls);
            break;
        case C_NUM_INVALID_OPT:
            switch (irand(11)) {
            case 0:
                o.tol = irand(2) ? (double)NAN : -1e-12;
                break;
            case 1:
                o.tol = irand(2) ? 0.0 : (double)INFINITY;
                break;
            case 9: /* out of [1e-15, 1e-3] */
                o.tol = irand(2) ? (irand(2) ? DBL_MAX : 2e-3) : 5e-16;
                break;
            case 10: /* in (0, 1e-6): a denormal or a tiny weight */
                o.mask[mask_index()] = irand(2) ? 1e-310 : 9.99e-7;
                break;
            case 2:
                o.max_iter = irand(2) ? 0 : -5;
                break;
            case 3:
                o.max_restarts = -1 - irand(1000);
                break;
            case 4:
                o.mask[mask_index()] = irand(2) ? (double)NAN : -1.0;
                break;
            case 5:
                for (k = 0; k < 6; ++k) {
                    o.mask[k] = 0.0;
                }
                break;
            case 6:
                o.min_norm = irand(2) ? (double)NAN : 1.5;
                break;
            case 7:
                o.lambda0 = irand(2) ? 0.0 : -(double)INFINITY;
                break;
            default:
                o.mask[mask_index()] = (double)INFINITY;
                break;
            }
            run_num(cat, T, q0, &o, 1, q, Tbuf, &calls);
            break;
        case C_NUM_REACHABLE:
            run_num(cat, T, irand(2) ? q0 : NULL, &o, 0, q, Tbuf, &calls);
            break;
        case C_NUM_RANDOM:
            random_rotation(T);
            for (k = 0; k < KG_POSE_R - 1; ++k) {
                T[pos_index(k)] = irand(4) ? uniform(-2.0, 2.0) * KG_REACH : PICK(tiny);
            }
            run_num(cat, T, q0, &o, 0, q, Tbuf, &calls);
            break;
        default: /* C_NUM_HUGE */
            k = irand(KG_POSE_R - 1);
            T[pos_index(k)] = PICK(huge_vals);
            if (irand(2)) { /* and another coordinate far */
                T[pos_index((k + 1) % (KG_POSE_R - 1))] = PICK(overflow_vals);
            }
            {
                /* a position whose squared norm overflows fails the target test (as
                   target_valid); a finite one is valid, and too far to converge */
                double p2 = 0.0;
                for (r = 0; r < KG_POSE_R - 1; ++r) {
                    p2 += T[pos_index(r)] * T[pos_index(r)];
                }
                run_num(cat, T, q0, &o, !isfinite(p2), q, Tbuf, &calls);
            }
            break;
        }
    }
    free(T);
    free(q0);
    free(q);
    free(Tbuf);
    return calls;
}
#endif

int main(int argc, char **argv)
{
    double scale = argc > 1 ? atof(argv[1]) : 1.0;
    long calls = 0, inputs = 0, failures = 0;
    int k;
    if (argc > 2) {
        max_printed = atol(argv[2]);
    }
    calls += fuzz_q((long)(KG_N_Q * scale));
#if KG_HAVE_IKINE
    calls += fuzz_ik((long)(KG_N_IK * scale));
#endif
#if KG_HAVE_IKINE_NUM
    calls += fuzz_num((long)(KG_N_NUM * scale));
#endif
    for (k = 0; k < C_COUNT; ++k) {
        inputs += cats[k].inputs;
        failures += cats[k].failures;
        printf("CAT %s %ld %ld %ld %.3g\n", cats[k].name, cats[k].inputs, cats[k].calls,
               cats[k].failures, cats[k].max_residual);
    }
    printf("TOTAL %ld %ld %ld\n", inputs, calls, failures);
    return 0;
}
