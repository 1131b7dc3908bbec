/*
 * Hand-written closed-form inverse kinematics of the UR5 (models/ur5.yaml, from its
 * URDF, base_link to tool0), after Hawkins, "Analytic Inverse Kinematics for the
 * Universal Robots UR-5/UR-10 Arms" (2013), written the way a careful engineer would,
 * sharing every angle and trig value between branches. The model factors
 * (`kingen factor models/ur5.yaml`) into the standard DH table, no base or tool:
 *
 *   link   theta     d          a         alpha
 *   1      q1        0.089159   0         -90 deg
 *   2      q2        0          0.425       0
 *   3      q3        0          0.39225     0
 *   4      q4        0.10915    0         -90 deg
 *   5      q5        0.09465    0          90 deg
 *   6      q6 + pi   0.0823     0           0
 *
 * (UR's own table has a2, a3 < 0 and alpha1 = +90 deg: the same arm in other frames.)
 * z_k is the axis of joint k + 1, p = T's translation, X6, Y6, Z6 = T's columns.
 *
 *   shoulder: p5 = p - d6 Z6 lies in the plane of axes 2-4, d4 from axis 1 along
 *             z1 = (-s1, c1, 0): -s1 p5x + c1 p5y = d4. With K = +-sqrt(r^2 - d4^2)
 *             (r^2 = p5x^2 + p5y^2) also c1 p5x + s1 p5y = K: c1, s1 by a 2x2 solve,
 *             q1 = atan2(s1, c1)                                       2 atan2, 1 sqrt
 *   wrist:    z1 in the tool frame is (s5 c6, -s5 s6, c5) (z1 = -y4): c5 = z1.Z6,
 *             |s5| = |(z1.X6, z1.Y6)|, q5 = +-acos(c5), q6 = atan2(-z1.Y6, z1.X6)
 *             for s5 > 0 and q6 + pi for s5 < 0 (Hawkins takes c5 from the position,
 *             (-s1 px + c1 py - d4) / d6; the orientation is better conditioned)
 *                                                  per shoulder 1 acos, 1 atan2, 1 sqrt
 *   q2+q3+q4: x4 = c5 (-c6 X6 + s6 Y6) + s5 Z6 = (cos q234, sin q234) in (x1, y1) with
 *             x1 = (c1, s1, 0), y1 = (0, 0, -1); the flipped wrist negates x4, so
 *             q234 + pi                                         per shoulder 1 atan2
 *   elbow:    o4 = p5 - d5 z4, z4 = -s6 X6 - c6 Y6 (negated for the flipped wrist); in
 *             frame 1 (X, Y) = (K -+ d5 z4.x1, d1 - p5z +- d5 z4z) = a2 (c2, s2) +
 *             a3 (c23, s23): c3 = (X^2 + Y^2 - a2^2 - a3^2) / (2 a2 a3), q3 = +-acos(c3),
 *             q2 = atan2(Y, X) -+ atan2(a3 |s3|, a2 + a3 c3), |s3| = sqrt(1 - c3^2),
 *             q4 = q234 - q2 - q3   per shoulder and wrist 1 acos, 2 atan2, 1 sqrt
 *
 * 14 atan2, 6 acos and 7 sqrt (inline sqrtsd) for all 8 solutions, no other libm call;
 * 5 atan2, 2 acos and 3 sqrt for one. (glibc's acos costs about half an atan2: ~70
 * against ~140 instructions here.) Each atan2 is `angle`, from atan as the generated
 * code's kg_atan2, so that both pay the same library cost.
 * Same signatures, NaN rows and return values as the kingen-generated ur5_ikine and
 * ur5_ikine_config; configuration numbering: bit 0 shoulder (K > 0, K < 0), bit 1 wrist
 * (s5 > 0, s5 < 0), bit 2 elbow (s3 > 0, s3 < 0). No validation of the target (neither
 * finiteness nor an orthonormal rotation, which the generated code checks). Reach is
 * clamped within a relative 1e-10 of the workspace boundary, beyond it the rows are NaN.
 * At s5 = 0 (axes 2-4 and 6 parallel) q6 is set to 0 and q4 carries q4 + q6.
 *
 * Not generated: a comparison point for bench/ikine_bench.py, which measures it in the
 * same harness, on the same targets, as the generated code (and checks every solution
 * against kingen's numpy reference before timing it).
 */
#include <math.h>

int hand_ur5_ikine(const double T[16], double q[8][6]);
int hand_ur5_ikine_config(const double T[16], unsigned config, double q[6]);

#define D1 0.089159
#define A2 0.425
#define A3 0.39225
#define D4 0.10915
#define D5 0.09465
#define D6 0.0823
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

static double wrap(double a) /* one turn at most */
{
    return a > PI ? a - 2.0 * PI : (a <= -PI ? a + 2.0 * PI : a);
}

static double flip(double a) /* a + pi wrapped, for a in (-pi, pi] */
{
    return a > 0.0 ? a - PI : a + PI;
}

static void nan_rows(double *q, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        q[i] = (double)NAN;
    }
}

/* p5 and K = |c1 p5x + s1 p5y|; 0 if the wrist centre is within d4 of axis 1. */
typedef struct {
    double p5[3], k, inv_r2;
} reach_t;

static int reach(const double T[16], reach_t *r)
{
    double r2, k2;
    r->p5[0] = T[3] - D6 * T[2];
    r->p5[1] = T[7] - D6 * T[6];
    r->p5[2] = T[11] - D6 * T[10];
    r2 = r->p5[0] * r->p5[0] + r->p5[1] * r->p5[1];
    k2 = r2 - D4 * D4;
    if (!(k2 >= -REACH * r2)) {
        return 0;
    }
    r->k = k2 > 0.0 ? sqrt(k2) : 0.0;
    r->inv_r2 = 1.0 / r2;
    return 1;
}

/* One shoulder: q1, c1, s1, the wrist for s5 > 0 and the quantities the elbow needs. */
typedef struct {
    double q1, c1, s1, k, q5, q6, q234, zx, zz;
} shoulder_t;

static void shoulder(const double T[16], const reach_t *r, double k, shoulder_t *s)
{
    const double c1 = (k * r->p5[0] + D4 * r->p5[1]) * r->inv_r2;
    const double s1 = (k * r->p5[1] - D4 * r->p5[0]) * r->inv_r2;
    /* z1 in the tool frame: (s5 c6, -s5 s6, c5) */
    const double vx = c1 * T[4] - s1 * T[0];
    const double vy = c1 * T[5] - s1 * T[1];
    const double c5 = c1 * T[6] - s1 * T[2];
    const double s5 = sqrt(vx * vx + vy * vy);
    double c6 = 1.0, s6 = 0.0, x4[3];
    int j;
    if (s5 > 1e-150) {
        const double inv = 1.0 / s5;
        c6 = vx * inv;
        s6 = -vy * inv;
    }
    for (j = 0; j < 3; ++j) {
        x4[j] = c5 * (s6 * T[4 * j + 1] - c6 * T[4 * j]) + s5 * T[4 * j + 2];
    }
    s->q1 = angle(s1, c1);
    s->c1 = c1;
    s->s1 = s1;
    s->k = k;
    /* |q5|: acos as Hawkins (c5 within [-1, 1] up to rounding) */
    s->q5 = c5 < 1.0 ? (c5 > -1.0 ? acos(c5) : PI) : 0.0;
    s->q6 = angle(s6, c6);
    s->q234 = angle(-x4[2], c1 * x4[0] + s1 * x4[1]);
    /* D5 z4 for s5 > 0: its component along x1 and its z */
    s->zx = -D5 * (c1 * (s6 * T[0] + c6 * T[1]) + s1 * (s6 * T[4] + c6 * T[5]));
    s->zz = -D5 * (s6 * T[8] + c6 * T[9]);
}

/* The elbow for one shoulder and wrist (w = +1: s5 > 0, -1: s5 < 0): both elbows into
   rows qp (s3 > 0) and qm (s3 < 0), or one (qm NULL, `minus` picks it); 0 if
   unreachable (the rows are then left alone). */
static int elbow(const reach_t *r, const shoulder_t *s, double w,
                 double *qp, double *qm, int minus)
{
    const double x = s->k - w * s->zx;
    const double y = D1 - r->p5[2] + w * s->zz;
    const double c3 = (x * x + y * y - (A2 * A2 + A3 * A3)) * (0.5 / (A2 * A3));
    const double q234 = w > 0.0 ? s->q234 : flip(s->q234);
    const double q5 = w > 0.0 ? s->q5 : -s->q5;
    const double q6 = w > 0.0 ? s->q6 : flip(s->q6);
    double s3, g, phi, beta, q2, q3, q4;
    int e;
    if (!(fabs(c3) <= 1.0 + REACH)) {
        return 0;
    }
    if (c3 < 1.0 && c3 > -1.0) {
        s3 = sqrt(1.0 - c3 * c3);
        g = acos(c3); /* |q3|: acos is half the instructions of atan2 in glibc */
    } else { /* stretched or folded within the reach tolerance */
        s3 = 0.0;
        g = c3 > 0.0 ? 0.0 : PI;
    }
    phi = angle(y, x);
    beta = angle(A3 * s3, A2 + A3 * c3);
    for (e = 0; e < 2; ++e) {
        double *row = qm ? (e ? qm : qp) : qp;
        if (!qm && e != minus) {
            continue;
        }
        q3 = e ? -g : g;
        q2 = wrap(e ? phi + beta : phi - beta);
        q4 = wrap(wrap(q234 - q2 - q3));
        row[0] = s->q1;
        row[1] = q2;
        row[2] = q3;
        row[3] = q4;
        row[4] = q5;
        row[5] = q6;
    }
    return 1;
}

int hand_ur5_ikine(const double T[16], double q[8][6])
{
    reach_t r;
    int sh, wr, n = 0;
    if (!reach(T, &r)) {
        nan_rows(&q[0][0], 48);
        return 0;
    }
    for (sh = 0; sh < 2; ++sh) { /* bit 0 */
        shoulder_t s;
        shoulder(T, &r, sh ? -r.k : r.k, &s);
        for (wr = 0; wr < 2; ++wr) { /* bit 1; bit 2 the elbow */
            const int c = sh | wr << 1;
            if (elbow(&r, &s, wr ? -1.0 : 1.0, q[c], q[c | 4], 0)) {
                n += 2;
            } else {
                nan_rows(q[c], 6);
                nan_rows(q[c | 4], 6);
            }
        }
    }
    return n;
}

int hand_ur5_ikine_config(const double T[16], unsigned config, double q[6])
{
    reach_t r;
    shoulder_t s;
    if (config >= 8 || !reach(T, &r)) {
        nan_rows(q, 6);
        return 1;
    }
    shoulder(T, &r, (config & 1u) ? -r.k : r.k, &s);
    if (!elbow(&r, &s, (config & 2u) ? -1.0 : 1.0, q, 0, (config & 4u) ? 1 : 0)) {
        nan_rows(q, 6);
        return 1;
    }
    return 0;
}
