/*
 * Hand-written closed-form inverse kinematics of the textbook Puma 560 (standard DH,
 * d1 = 0, a2 = 0.4318, d3 = 0.15, a3 = 0.0203, d4 = 0.4318, no base or tool), written the
 * way a careful engineer would, sharing every angle and trig value between branches:
 *
 *   shoulder: (px, py) = R(q1) (X, -d3) with X = +-sqrt(px^2 + py^2 - d3^2);
 *             c1, s1 by a 2x2 solve (no sin/cos), q1 = atan2(s1, c1)      2 atan2, 1 sqrt
 *   elbow:    K = (X^2 + pz^2 - a2^2 - a3^2 - d4^2) / (2 a2) = a3 c3 - d4 s3 is the same
 *             for both shoulders; W = a3 s3 + d4 c3 = +-sqrt(a3^2 + d4^2 - K^2);
 *             q3 = +-atan2(|W|, K) - atan2(d4, a3); c3, s3 by a 2x2 solve   1 atan2, 1 sqrt
 *   q2:       (X, pz) = R(q2) (a2 + K, W): q2 = atan2(pz, X) - atan2(W, a2 + K), where
 *             the second term only changes sign with W and the first for -X is
 *             pi - atan2(pz, X) (mod 2 pi); c2, s2 by a 2x2 solve             2 atan2
 *   wrist:    M = R03^T R (rows shared where they depend on q1 only); no flip
 *             q4 = atan2(M12, M02), q5 = atan2(-sqrt(M02^2 + M12^2), M22), q6 from rows 0-1
 *             of M and (c4, s4) ~ (M02, M12), so q4 + q6 stays right at q5 = 0; the flipped
 *             wrist is (q4 +- pi, -q5, q6 +- pi)                           12 atan2, 4 sqrt
 *
 * 17 atan2 and 6 sqrt (inline sqrtsd) for all 8 solutions; 6 atan2 and 3 sqrt for one
 * (q2 = atan2 of the 2x2 solve there). Each atan2 is `angle`, from atan as the generated
 * code's kg_atan2 (glibc's atan2 costs twice its atan: the same library cost for both).
 * Same signatures, configuration numbering (bit 0 shoulder r/l, bit 1 elbow u/d, bit 2
 * wrist n/f), NaN rows and return values as the kingen-generated puma560_ikine and
 * puma560_ikine_config; the target is checked for finiteness only (not for an
 * orthonormal rotation, which the generated code also checks). Reach is clamped within a
 * relative 1e-10 of the workspace boundary, beyond it every row is NaN.
 *
 * Not generated: a comparison point for bench/ikine_bench.py, which measures it in the
 * same harness, on the same targets, as the generated code (and checks every solution
 * against kingen's numpy reference before timing it).
 */
#include <math.h>

int hand_puma560_ikine(const double T[16], double q[8][6]);
int hand_puma560_ikine_config(const double T[16], unsigned config, double q[6]);

#define A2 0.4318
#define A3 0.0203
#define D3 0.15
#define D4 0.4318
#define RHO2 (A3 * A3 + D4 * D4)
#define BETA 1.5238184104468135 /* atan2(d4, a3) */
#define PI 3.141592653589793
#define REACH 1e-10

/* atan2 from atan of the smaller |.| over the larger, as the generated code's kg_atan2
   (glibc's atan2 costs about twice its atan); the library's atan2 for |y| = |x| and NaN. */
static inline double angle(double y, double x)
{
    const double ax = fabs(x), ay = fabs(y);
    if (ay < ax) {
        const double a = atan(y / x);
        return x > 0.0 ? a : copysign(PI, y) + a;
    }
    if (ax < ay) {
        return copysign(0.5 * PI, y) - atan(x / y);
    }
    return atan2(y, x);
}

static double wrap(double a)
{
    return a > PI ? a - 2.0 * PI : (a <= -PI ? a + 2.0 * PI : a);
}

static double flip(double a) /* a + pi wrapped, for a in (-pi, pi] */
{
    return a > 0.0 ? a - PI : a + PI;
}

static int finite_target(const double T[16])
{
    int i;
    for (i = 0; i < 12; ++i) {
        if (!isfinite(T[i])) {
            return 0;
        }
    }
    return 1;
}

/* Shoulder and elbow quantities common to every configuration; 0 if unreachable. */
typedef struct {
    double xa, k, wa, inv_r2, inv_n;
} arm_t;

static int arm(const double T[16], arm_t *a)
{
    const double px = T[3], py = T[7], pz = T[11];
    const double r2 = px * px + py * py;
    const double x2 = r2 - D3 * D3;
    double w2;
    if (!finite_target(T) || !(x2 >= -REACH * r2)) {
        return 0;
    }
    a->xa = x2 > 0.0 ? sqrt(x2) : 0.0;
    a->k = (x2 + pz * pz - (A2 * A2 + RHO2)) * (0.5 / A2);
    w2 = RHO2 - a->k * a->k;
    if (!(w2 >= -REACH * RHO2)) {
        return 0;
    }
    a->wa = w2 > 0.0 ? sqrt(w2) : 0.0;
    a->inv_r2 = 1.0 / r2;
    a->inv_n = 1.0 / (x2 + pz * pz);
    return 1;
}

/* Rows of R01^T R that depend on q1 only: u = c1 R0 + s1 R1, v = -s1 R0 + c1 R1. */
typedef struct {
    double q1, u[3], v[3];
} shoulder_t;

static void shoulder(const double T[16], const arm_t *a, double x, shoulder_t *s)
{
    const double px = T[3], py = T[7];
    const double c1 = (x * px - D3 * py) * a->inv_r2;
    const double s1 = (D3 * px + x * py) * a->inv_r2;
    int j;
    s->q1 = angle(s1, c1); /* atan2 is in (-pi, pi] already: no wrap */
    for (j = 0; j < 3; ++j) {
        s->u[j] = c1 * T[j] + s1 * T[4 + j];
        s->v[j] = c1 * T[4 + j] - s1 * T[j];
    }
}

/* c2, s2 and the wrist for one shoulder and elbow: writes q[2..5] of the unflipped row
   and returns q2 = angle(sy, cy) if `with_q2`, else 0 (the caller has it). */
static double arm_wrist(const double T[16], const arm_t *a, const shoulder_t *s, double x,
                        double w, double q3, double c3, double s3, int with_q2, double *q)
{
    const double pz = T[11];
    const double A = A2 + a->k;
    const double cy = A * x + w * pz, sy = A * pz - w * x;
    const double c2 = cy * a->inv_n, s2 = sy * a->inv_n;
    const double c23 = c2 * c3 - s2 * s3, s23 = s2 * c3 + c2 * s3;
    const double m00 = c23 * s->u[0] + s23 * T[8];
    const double m01 = c23 * s->u[1] + s23 * T[9];
    const double m02 = c23 * s->u[2] + s23 * T[10];
    const double m12 = s->v[2];
    const double m22 = c23 * T[10] - s23 * s->u[2];
    const double s5 = sqrt(m02 * m02 + m12 * m12);
    double c4 = m02, s4 = m12, n5 = -s5; /* (cos q4, sin q4) times s5 > 0; sin q5 */
    if (!(s5 > 1e-150)) { /* wrist singular: q4 = 0, q6 carries q4 + q6 */
        c4 = 1.0;
        s4 = 0.0;
        n5 = -m02;
    }
    q[2] = q3;
    q[3] = angle(s4, c4);
    q[4] = angle(n5, m22);
    q[5] = angle(c4 * s->v[0] - s4 * m00, c4 * s->v[1] - s4 * m01);
    return with_q2 ? angle(sy, cy) : 0.0;
}

static void nan_rows(double *q, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        q[i] = (double)NAN;
    }
}

int hand_puma560_ikine(const double T[16], double q[8][6])
{
    arm_t a;
    double g, h, f0, q3[2], c3[2], s3[2], w[2];
    int sh, el, j;
    if (!arm(T, &a)) {
        nan_rows(&q[0][0], 48);
        return 0;
    }
    /* elbow index e: W = -|W| (e = 0), +|W| (e = 1); q3 = atan2(W, K) - beta */
    g = angle(a.wa, a.k);
    h = angle(a.wa, A2 + a.k); /* atan2(W, a2 + K) for W = +|W| */
    for (el = 0; el < 2; ++el) {
        w[el] = el ? a.wa : -a.wa;
        q3[el] = wrap((el ? g : -g) - BETA);
        c3[el] = (A3 * a.k + D4 * w[el]) * (1.0 / RHO2);
        s3[el] = (A3 * w[el] - D4 * a.k) * (1.0 / RHO2);
    }
    f0 = angle(T[11], a.xa);
    for (sh = 0; sh < 2; ++sh) { /* bit 0: r (X > 0), l (X < 0) */
        const double x = sh ? -a.xa : a.xa;
        shoulder_t s;
        /* q2 = f - atan2(W, a2 + K), f = atan2(pz, X); atan2(pz, -X) = pi - atan2(pz, X)
           modulo 2 pi (the wrap below), so one atan2 serves both shoulders */
        const double f = sh ? PI - f0 : f0;
        shoulder(T, &a, x, &s);
        for (el = 0; el < 2; ++el) { /* bit 1: u, d; W < 0 for ru and ld */
            const int e = (sh ^ el) ? 1 : 0;
            double *qn = q[sh | el << 1], *qf = q[sh | el << 1 | 4];
            qn[0] = s.q1;
            qn[1] = wrap(e ? f - h : f + h);
            arm_wrist(T, &a, &s, x, w[e], q3[e], c3[e], s3[e], 0, qn);
            for (j = 0; j < 3; ++j) {
                qf[j] = qn[j];
            }
            qf[3] = flip(qn[3]);
            qf[4] = wrap(-qn[4]);
            qf[5] = flip(qn[5]);
        }
    }
    return 8;
}

int hand_puma560_ikine_config(const double T[16], unsigned config, double q[6])
{
    arm_t a;
    shoulder_t s;
    double x, w, q3, c3, s3;
    if (config >= 8 || !arm(T, &a)) {
        nan_rows(q, 6);
        return 1;
    }
    x = (config & 1u) ? -a.xa : a.xa;
    w = ((config ^ (config >> 1)) & 1u) ? a.wa : -a.wa;
    q3 = wrap(angle(w, a.k) - BETA);
    c3 = (A3 * a.k + D4 * w) * (1.0 / RHO2);
    s3 = (A3 * w - D4 * a.k) * (1.0 / RHO2);
    shoulder(T, &a, x, &s);
    q[0] = s.q1;
    q[1] = arm_wrist(T, &a, &s, x, w, q3, c3, s3, 1, q);
    if (config & 4u) {
        q[3] = flip(q[3]);
        q[4] = wrap(-q[4]);
        q[5] = flip(q[5]);
    }
    return 0;
}
