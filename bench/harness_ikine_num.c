/*
 * Timing / instruction-count harness for kingen's generated numerical IK and Jacobians.
 *
 * Built by bench/ikine_num_bench.py together with the generated `<name>.c`, as separate
 * translation units with -O2 (no LTO: every call is a real call). `kb_ik_config.h` is
 * rendered per model by the benchmark: it includes the generated header and defines
 * KB_PREFIX(fn) (e.g. puma560_##fn), KB_DOF, KB_POSE (16 or 9), KB_ROWS (6 or 3) and the
 * joint ranges kb_qlo/kb_qhi.
 *
 *   harness ik CASES OUT REPS   REPS timed passes over every case of CASES (binary: the
 *                               count M as a double, then per case the target pose and the
 *                               start q0); prints the ns/solve of each pass (after one
 *                               warm-up pass) and writes per case: status iterations
 *                               attempts residual q... to OUT (%.17g)
 *   harness ikcount CASES K     solves the first K cases once (callgrind: run twice with
 *                               different K and take the difference)
 *   harness jtime REPS          ns/call of jacob0, fkine_jacob0, fkine and manipulability,
 *                               REPS rounds of one pass each over KB_NQ distinct
 *                               configurations (interleaved, after a warm-up pass)
 *   harness jcount FN CALLS     CALLS calls of FN (jacob0, fkine_jacob0, fkine) cycling
 *                               over the configurations, nothing timed (callgrind)
 *   harness jcheck              prints q and J = jacob0(q) of configuration 0 (%.17g)
 *
 * KB_NQ = 65536 distinct configurations, uniform within the joint ranges (with fewer the
 * branch predictor learns libm's argument-reduction branches). Results go to a volatile
 * sink. Default IK options (KG_IK_OPTIONS_DEFAULT).
 */
#define _POSIX_C_SOURCE 199309L

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kb_ik_config.h"

#define KB_NQ 65536
#define KB_J (KB_ROWS * KB_DOF)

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

/* ------------------------------------------------------------------ IK cases */

static long kb_m;
static double (*kb_T)[KB_POSE];
static double (*kb_q0)[KB_DOF];

static int read_cases(const char *path)
{
    FILE *f = fopen(path, "rb");
    double m;
    if (!f || fread(&m, sizeof m, 1, f) != 1) {
        return 0;
    }
    kb_m = (long)m;
    kb_T = malloc(sizeof *kb_T * (size_t)kb_m);
    kb_q0 = malloc(sizeof *kb_q0 * (size_t)kb_m);
    for (long i = 0; i < kb_m; ++i) {
        if (fread(kb_T[i], sizeof(double), KB_POSE, f) != KB_POSE
            || fread(kb_q0[i], sizeof(double), KB_DOF, f) != KB_DOF) {
            return 0;
        }
    }
    fclose(f);
    return 1;
}

static void solve_all(long count, FILE *out)
{
    kg_ik_options opt = KG_IK_OPTIONS_DEFAULT;
    kg_ik_info info;
    double q[KB_DOF];
    for (long i = 0; i < count; ++i) {
        int s = KB_PREFIX(ikine_num_info)(kb_T[i], kb_q0[i], &opt, q, &info);
        kb_sink = q[0];
        if (out) {
            fprintf(out, "%d %d %d %.17g", s, info.iterations, info.attempts, info.residual);
            for (int j = 0; j < KB_DOF; ++j) {
                fprintf(out, " %.17g", q[j]);
            }
            fputc('\n', out);
        }
    }
}

/* ------------------------------------------------------------------ Jacobians */

static void pass_jacob0(void)
{
    double J[KB_J];
    for (long i = 0; i < KB_NQ; ++i) {
        KB_PREFIX(jacob0)(kb_q[i], J);
        kb_sink = J[0];
    }
}

static void pass_fkine_jacob0(void)
{
    double T[KB_POSE], J[KB_J];
    for (long i = 0; i < KB_NQ; ++i) {
        KB_PREFIX(fkine_jacob0)(kb_q[i], T, J);
        kb_sink = J[0] + T[0];
    }
}

static void pass_fkine(void)
{
    double T[KB_POSE];
    for (long i = 0; i < KB_NQ; ++i) {
        KB_PREFIX(fkine)(kb_q[i], T);
        kb_sink = T[0];
    }
}

static void pass_manipulability(void)
{
    for (long i = 0; i < KB_NQ; ++i) {
        kb_sink = KB_PREFIX(manipulability)(kb_q[i]);
    }
}

static void count_calls(const char *fn, long n)
{
    double T[KB_POSE], J[KB_J];
    long i = 0;
    int which = strcmp(fn, "jacob0") == 0 ? 0 : strcmp(fn, "fkine_jacob0") == 0 ? 1 : 2;
    while (n-- > 0) {
        if (which == 0) {
            KB_PREFIX(jacob0)(kb_q[i], J);
            kb_sink = J[0];
        } else if (which == 1) {
            KB_PREFIX(fkine_jacob0)(kb_q[i], T, J);
            kb_sink = J[0] + T[0];
        } else {
            KB_PREFIX(fkine)(kb_q[i], T);
            kb_sink = T[0];
        }
        i = (i + 1) & (KB_NQ - 1);
    }
}

static int usage(const char *argv0)
{
    fprintf(stderr, "usage: %s ik CASES OUT REPS | ikcount CASES K | jtime REPS | "
            "jcount FN CALLS | jcheck\n", argv0);
    return 2;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        return usage(argv[0]);
    }
    if (strcmp(argv[1], "ik") == 0 && argc == 5) {
        long reps = atol(argv[4]);
        FILE *out;
        if (!read_cases(argv[2])) {
            fprintf(stderr, "cannot read %s\n", argv[2]);
            return 1;
        }
        solve_all(kb_m, NULL); /* warm-up */
        for (long r = 0; r < reps; ++r) {
            double t0 = now_ns();
            solve_all(kb_m, NULL);
            double t1 = now_ns();
            printf("%.4f\n", (t1 - t0) / (double)kb_m);
        }
        out = fopen(argv[3], "w");
        solve_all(kb_m, out);
        fclose(out);
        return 0;
    }
    if (strcmp(argv[1], "ikcount") == 0 && argc == 4) {
        long k = atol(argv[3]);
        if (!read_cases(argv[2])) {
            return 1;
        }
        solve_all(k < kb_m ? k : kb_m, NULL);
        return 0;
    }
    make_inputs();
    if (strcmp(argv[1], "jtime") == 0 && argc == 3) {
        long reps = atol(argv[2]);
        void (*passes[4])(void) = {pass_jacob0, pass_fkine_jacob0, pass_fkine, pass_manipulability};
        for (int p = 0; p < 4; ++p) {
            passes[p](); /* warm-up */
        }
        for (long r = 0; r < reps; ++r) { /* interleaved: load changes hit every function */
            for (int p = 0; p < 4; ++p) {
                double t0 = now_ns();
                passes[p]();
                double t1 = now_ns();
                printf("%d %.4f\n", p, (t1 - t0) / KB_NQ);
            }
        }
        return 0;
    }
    if (strcmp(argv[1], "jcount") == 0 && argc == 4) {
        count_calls(argv[2], atol(argv[3]));
        return 0;
    }
    if (strcmp(argv[1], "jcheck") == 0) {
        double J[KB_J];
        KB_PREFIX(jacob0)(kb_q[0], J);
        for (int j = 0; j < KB_DOF; ++j) {
            printf("%.17g%c", kb_q[0][j], j + 1 < KB_DOF ? ' ' : '\n');
        }
        for (int k = 0; k < KB_J; ++k) {
            printf("%.17g%c", J[k], k + 1 < KB_J ? ' ' : '\n');
        }
        return 0;
    }
    return usage(argv[0]);
}
