/*
 * Timing / instruction-count harness for a kingen-generated `<name>_fkine`.
 *
 * Built by bench/fkine_bench.py together with the generated `<name>.c`, compiled as
 * separate translation units with -O2 (no LTO, so the call is a real call).
 * `kb_config.h` is rendered per model by the benchmark; it includes the generated
 * header and defines KB_FKINE, KB_DOF, KB_POSE and the joint limits kb_qlo/kb_qhi.
 *
 *   harness time REPS     REPS timed passes over KB_NQ distinct inputs; prints the
 *                         ns/call of every pass, one per line (after one warm-up pass)
 *   harness count CALLS   CALLS calls cycling over the inputs, nothing timed (callgrind:
 *                         run twice with different CALLS and take the difference)
 *   harness check         prints q and T of input 0 (%.17g) for a sanity check
 *
 * KB_NQ = 65536 distinct configurations (uniform within the joint limits): with fewer
 * the branch predictor learns libm's argument-reduction branches and the figure is
 * optimistic. Every result goes to a volatile sink.
 */
#define _POSIX_C_SOURCE 199309L

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kb_config.h"

#define KB_NQ 65536

static double kb_q[KB_NQ][KB_DOF];
volatile double kb_sink;

static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static void make_inputs(void)
{
    uint64_t state = 12345u;
    for (long i = 0; i < KB_NQ; ++i) {
        for (int j = 0; j < KB_DOF; ++j) {
            double u = (double)(splitmix64(&state) >> 11) * (1.0 / 9007199254740992.0);
            kb_q[i][j] = kb_qlo[j] + u * (kb_qhi[j] - kb_qlo[j]);
        }
    }
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void pass(void)
{
    double T[KB_POSE];
    for (long i = 0; i < KB_NQ; ++i) {
        KB_FKINE(kb_q[i], T);
        kb_sink = T[KB_SINK];
    }
}

static void calls(long n)
{
    double T[KB_POSE];
    long i = 0;
    while (n-- > 0) {
        KB_FKINE(kb_q[i], T);
        kb_sink = T[KB_SINK];
        i = (i + 1) & (KB_NQ - 1);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s time REPS | count CALLS | check\n", argv[0]);
        return 2;
    }
    make_inputs();
    if (strcmp(argv[1], "time") == 0 && argc == 3) {
        long reps = atol(argv[2]);
        pass(); /* warm-up: caches, page faults, frequency */
        for (long r = 0; r < reps; ++r) {
            double t0 = now_ns();
            pass();
            double t1 = now_ns();
            printf("%.4f\n", (t1 - t0) / KB_NQ);
        }
        return 0;
    }
    if (strcmp(argv[1], "count") == 0 && argc == 3) {
        calls(atol(argv[2]));
        return 0;
    }
    if (strcmp(argv[1], "check") == 0) {
        double T[KB_POSE];
        KB_FKINE(kb_q[0], T);
        for (int j = 0; j < KB_DOF; ++j)
            printf("%.17g%c", kb_q[0][j], j + 1 < KB_DOF ? ' ' : '\n');
        for (int k = 0; k < KB_POSE; ++k)
            printf("%.17g%c", T[k], k + 1 < KB_POSE ? ' ' : '\n');
        return 0;
    }
    fprintf(stderr, "usage: %s time REPS | count CALLS | check\n", argv[0]);
    return 2;
}
