/*
 * Hand-expanded forward kinematics of the textbook Puma 560 (standard DH, d1 = 0,
 * a2 = 0.4318, d3 = 0.15, a3 = 0.0203, d4 = 0.4318), written the way a careful
 * engineer would: one sin/cos pair per joint, the parallel joints 2 and 3 combined
 * by the angle-sum formulas (c23, s23), the wrist rotation R36 formed first, then
 * rotated by q2+q3 in the arm plane and finally by q1 about the base axis.
 *
 * Not generated: a comparison point for bench/fkine_bench.py, which measures it in
 * the same harness, on the same inputs, as the generated `puma560_fkine` (and checks
 * it against kingen's numpy reference before timing it).
 */
#include <math.h>

void hand_puma560_fkine(const double q[6], double T[16]);

void hand_puma560_fkine(const double q[6], double T[16])
{
    const double a2 = 0.4318, a3 = 0.0203, d3 = 0.15, d4 = 0.4318;
    const double c1 = cos(q[0]), s1 = sin(q[0]);
    const double c2 = cos(q[1]), s2 = sin(q[1]);
    const double c3 = cos(q[2]), s3 = sin(q[2]);
    const double c4 = cos(q[3]), s4 = sin(q[3]);
    const double c5 = cos(q[4]), s5 = sin(q[4]);
    const double c6 = cos(q[5]), s6 = sin(q[5]);
    const double c23 = c2 * c3 - s2 * s3;
    const double s23 = s2 * c3 + c2 * s3;

    /* Wrist R36 = R4 R5 R6 (column j: w0j, w1j, w2j); w02, w12, w21 negated below. */
    const double c4c5 = c4 * c5, s4c5 = s4 * c5;
    const double w00 = c4c5 * c6 - s4 * s6, w01 = -(c4c5 * s6 + s4 * c6);
    const double w10 = s4c5 * c6 + c4 * s6, w11 = c4 * c6 - s4c5 * s6;
    const double n02 = c4 * s5, n12 = s4 * s5;        /* w02 = -n02, w12 = -n12 */
    const double w20 = s5 * c6, n21 = s5 * s6;        /* w21 = -n21, w22 = c5   */

    /* Rotate by q2 + q3 (u: in-plane x, z: base z), then by q1 with v = w1j. */
    const double u0 = c23 * w00 - s23 * w20, z0 = s23 * w00 + c23 * w20;
    const double u1 = c23 * w01 + s23 * n21, z1 = s23 * w01 - c23 * n21;
    const double nu2 = c23 * n02 + s23 * c5, z2 = c23 * c5 - s23 * n02;  /* u2 = -nu2 */

    /* Position: p13 = (px, py, d3) in frame 1, then rotated by q1. */
    const double px = a2 * c2 + a3 * c23 - d4 * s23;
    const double py = a2 * s2 + a3 * s23 + d4 * c23;

    T[0] = c1 * u0 - s1 * w10;
    T[1] = c1 * u1 - s1 * w11;
    T[2] = s1 * n12 - c1 * nu2;
    T[3] = c1 * px + s1 * d3;
    T[4] = s1 * u0 + c1 * w10;
    T[5] = s1 * u1 + c1 * w11;
    T[6] = -(s1 * nu2 + c1 * n12);
    T[7] = s1 * px - c1 * d3;
    T[8] = z0;
    T[9] = z1;
    T[10] = z2;
    T[11] = py;
    T[12] = 0.0;
    T[13] = 0.0;
    T[14] = 0.0;
    T[15] = 1.0;
}
