/*
 * Timing / instruction-count harness for a kingen-generated closed-form inverse kinematics
 * (`<name>_ikine`: all solutions, `<name>_ikine_config`: one configuration, and, where
 * KB_IKNEAREST is defined, `<name>_ikine_nearest`: the solution nearest q_prev).
 *
 * Built by bench/ikine_bench.py together with the generated `<name>.c` (or a hand-written
 * solver of the same signatures), compiled as separate translation units with -O2 (no LTO,
 * so every call is a real call). `kb_config.h` is rendered per model by the benchmark; it
 * includes the solver's declarations and defines KB_IKINE, KB_IKCONFIG, KB_DOF, KB_NSOL
 * and KB_TGT (the number of doubles of one target: 16 for a 4x4 pose).
 *
 * The targets are read from a file of KB_NQ * KB_TGT native doubles (written by the
 * benchmark: fkine of random joint vectors within the limits, so every target is
 * reachable and they are all distinct). With fewer distinct targets the branch predictor
 * learns libm's branches and the figure is optimistic.
 *
 *   harness TARGETS time all REPS        REPS timed passes over the KB_NQ targets calling
 *                                        KB_IKINE; prints ns/call of every pass (after one
 *                                        warm-up pass), one per line
 *   harness TARGETS time config C REPS   the same for KB_IKCONFIG with configuration C;
 *                                        C = -1 cycles through the configurations (call i
 *                                        uses configuration i mod KB_NSOL)
 *   harness TARGETS count all CALLS      CALLS calls cycling over the targets, nothing timed
 *   harness TARGETS count config C CALLS (callgrind: run twice with different CALLS and
 *                                        take the difference, which cancels start-up)
 *   harness TARGETS solve M OUT          for the first M targets writes to OUT (native
 *                                        doubles): the return value of KB_IKINE and its
 *                                        KB_NSOL x KB_DOF rows, then for every configuration
 *                                        c the status of KB_IKCONFIG(c) and its KB_DOF values
 *   harness TARGETS time nearest REPS    (KB_IKNEAREST) as `time all` for KB_IKNEAREST, q_prev
 *   harness TARGETS count nearest CALLS  of target i read from TARGETS.qprev (KB_NQ * KB_DOF
 *   harness TARGETS nearest M OUT        doubles); `nearest` writes the status and KB_DOF
 *                                        values of each of the first M targets to OUT
 *
 * Every result goes to a volatile sink.
 */
#define _POSIX_C_SOURCE 199309L

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kb_config.h"

#define KB_NQ 65536

static double kb_t[KB_NQ][KB_TGT];
#ifdef KB_IKNEAREST
static double kb_qprev[KB_NQ][KB_DOF];
#endif
volatile double kb_sink;
volatile int kb_isink;

static int load_targets(const char *path)
{
    FILE *f = fopen(path, "rb");
    size_t got;
    if (!f) {
        perror(path);
        return 0;
    }
    got = fread(kb_t, sizeof(double), (size_t)KB_NQ * KB_TGT, f);
    fclose(f);
    if (got != (size_t)KB_NQ * KB_TGT) {
        fprintf(stderr, "%s: expected %d doubles, read %zu\n", path, KB_NQ * KB_TGT, got);
        return 0;
    }
#ifdef KB_IKNEAREST
    {
        char qpath[4096];
        snprintf(qpath, sizeof qpath, "%s.qprev", path);
        f = fopen(qpath, "rb");
        if (!f) {
            perror(qpath);
            return 0;
        }
        got = fread(kb_qprev, sizeof(double), (size_t)KB_NQ * KB_DOF, f);
        fclose(f);
        if (got != (size_t)KB_NQ * KB_DOF) {
            fprintf(stderr, "%s: expected %d doubles, read %zu\n", qpath, KB_NQ * KB_DOF, got);
            return 0;
        }
    }
#endif
    return 1;
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void pass_all(void)
{
    double q[KB_NSOL][KB_DOF];
    for (long i = 0; i < KB_NQ; ++i) {
        kb_isink = KB_IKINE(kb_t[i], q);
        kb_sink = q[KB_NSOL - 1][KB_DOF - 1];
    }
}

static void pass_config(int c)
{
    double q[KB_DOF];
    if (c < 0) {
        for (long i = 0; i < KB_NQ; ++i) {
            kb_isink = KB_IKCONFIG(kb_t[i], (unsigned)(i % KB_NSOL), q);
            kb_sink = q[KB_DOF - 1];
        }
        return;
    }
    for (long i = 0; i < KB_NQ; ++i) {
        kb_isink = KB_IKCONFIG(kb_t[i], (unsigned)c, q);
        kb_sink = q[KB_DOF - 1];
    }
}

static void calls_all(long n)
{
    double q[KB_NSOL][KB_DOF];
    long i = 0;
    while (n-- > 0) {
        kb_isink = KB_IKINE(kb_t[i], q);
        kb_sink = q[KB_NSOL - 1][KB_DOF - 1];
        i = (i + 1) & (KB_NQ - 1);
    }
}

static void calls_config(int c, long n)
{
    double q[KB_DOF];
    long i = 0, k = 0;
    while (n-- > 0) {
        kb_isink = KB_IKCONFIG(kb_t[i], (unsigned)(c < 0 ? k % KB_NSOL : c), q);
        kb_sink = q[KB_DOF - 1];
        i = (i + 1) & (KB_NQ - 1);
        ++k;
    }
}

#ifdef KB_IKNEAREST
static void pass_nearest(void)
{
    double q[KB_DOF];
    for (long i = 0; i < KB_NQ; ++i) {
        kb_isink = KB_IKNEAREST(kb_t[i], kb_qprev[i], q);
        kb_sink = q[KB_DOF - 1];
    }
}

static void calls_nearest(long n)
{
    double q[KB_DOF];
    long i = 0;
    while (n-- > 0) {
        kb_isink = KB_IKNEAREST(kb_t[i], kb_qprev[i], q);
        kb_sink = q[KB_DOF - 1];
        i = (i + 1) & (KB_NQ - 1);
    }
}

static int solve_nearest(long m, const char *path)
{
    double q[KB_DOF], v;
    FILE *f = fopen(path, "wb");
    if (!f) {
        perror(path);
        return 1;
    }
    for (long i = 0; i < m && i < KB_NQ; ++i) {
        v = (double)KB_IKNEAREST(kb_t[i], kb_qprev[i], q);
        fwrite(&v, sizeof v, 1, f);
        fwrite(q, sizeof q, 1, f);
    }
    return fclose(f) != 0;
}
#endif

static int solve(long m, const char *path)
{
    double q[KB_NSOL][KB_DOF], q1[KB_DOF], v;
    FILE *f = fopen(path, "wb");
    if (!f) {
        perror(path);
        return 1;
    }
    for (long i = 0; i < m && i < KB_NQ; ++i) {
        v = (double)KB_IKINE(kb_t[i], q);
        fwrite(&v, sizeof v, 1, f);
        fwrite(q, sizeof q, 1, f);
        for (int c = 0; c < KB_NSOL; ++c) {
            v = (double)KB_IKCONFIG(kb_t[i], (unsigned)c, q1);
            fwrite(&v, sizeof v, 1, f);
            fwrite(q1, sizeof q1, 1, f);
        }
    }
    return fclose(f) != 0;
}

static void report(double ns)
{
    printf("%.4f\n", ns / KB_NQ);
}

int main(int argc, char **argv)
{
    const char *usage = "usage: %s TARGETS time all REPS | time config C REPS | "
                        "count all CALLS | count config C CALLS | solve M OUT | "
                        "time nearest REPS | count nearest CALLS | nearest M OUT\n";
    if (argc < 4 || !load_targets(argv[1])) {
        fprintf(stderr, usage, argv[0]);
        return 2;
    }
    if (strcmp(argv[2], "time") == 0 && strcmp(argv[3], "all") == 0 && argc == 5) {
        long reps = atol(argv[4]);
        pass_all(); /* warm-up: caches, page faults, frequency */
        for (long r = 0; r < reps; ++r) {
            double t0 = now_ns();
            pass_all();
            report(now_ns() - t0);
        }
        return 0;
    }
    if (strcmp(argv[2], "time") == 0 && strcmp(argv[3], "config") == 0 && argc == 6) {
        int c = atoi(argv[4]);
        long reps = atol(argv[5]);
        pass_config(c);
        for (long r = 0; r < reps; ++r) {
            double t0 = now_ns();
            pass_config(c);
            report(now_ns() - t0);
        }
        return 0;
    }
    if (strcmp(argv[2], "count") == 0 && strcmp(argv[3], "all") == 0 && argc == 5) {
        calls_all(atol(argv[4]));
        return 0;
    }
    if (strcmp(argv[2], "count") == 0 && strcmp(argv[3], "config") == 0 && argc == 6) {
        calls_config(atoi(argv[4]), atol(argv[5]));
        return 0;
    }
    if (strcmp(argv[2], "solve") == 0 && argc == 5) {
        return solve(atol(argv[3]), argv[4]);
    }
#ifdef KB_IKNEAREST
    if (strcmp(argv[2], "time") == 0 && strcmp(argv[3], "nearest") == 0 && argc == 5) {
        long reps = atol(argv[4]);
        pass_nearest();
        for (long r = 0; r < reps; ++r) {
            double t0 = now_ns();
            pass_nearest();
            report(now_ns() - t0);
        }
        return 0;
    }
    if (strcmp(argv[2], "count") == 0 && strcmp(argv[3], "nearest") == 0 && argc == 5) {
        calls_nearest(atol(argv[4]));
        return 0;
    }
    if (strcmp(argv[2], "nearest") == 0 && argc == 5) {
        return solve_nearest(atol(argv[3]), argv[4]);
    }
#endif
    fprintf(stderr, usage, argv[0]);
    return 2;
}
