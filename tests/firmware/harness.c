/* Firmware test harness: runs a model's generated functions on a fixed list of inputs
 * and prints every result as the hexadecimal bit pattern of the value (exact, no libc
 * printf needed) over semihosting. The model-specific part (the generated header, the
 * inputs and one small wrapper per function) is `kg_cases.h`, written by
 * tests/firmware/fwbuild.py (cases_header) next to the generated code.
 *
 * KG_REAL is the generated code's floating-point type (double now; float for a
 * single-precision build). KG_EXIT_STATUS, if defined, replaces main's return value
 * (the test that QEMU's exit status is the program's).
 *
 * Output, one record a line (H = hex bits of one KG_REAL):
 *   BEGIN <model> <sizeof(KG_REAL)>
 *   STARTUP <ok|bad>                 .data copied and .bss zeroed by startup.c
 *   Q <function> <case> H...         a function of q: its outputs, concatenated
 *   TV <case> <0|1>                  <model>_target_valid
 *   IK <case> <n> H...               <model>_ikine: count, then NSOL x DOF values
 *   IKC <case> <config> <ret> H...   <model>_ikine_config
 *   IKN <case> <status> H... R       <model>_ikine_num: status, q, residual
 *   STACK <function> <bytes>         deepest stack a call used, libm included (max
 *                                    over the cases; measured by painting the stack)
 *   END
 */
#include <stdint.h>
#include <string.h>

#include "semihost.h"

#ifndef KG_REAL
#define KG_REAL double
#endif
typedef KG_REAL kg_real;

/* A generated function of the joint coordinates, wrapped to write all its outputs into
 * one array of `nout` values. */
struct kg_qfn {
    const char *name;
    void (*call)(const kg_real *q, kg_real *out);
    int nout;
};

#include "kg_cases.h"

/* Startup self-check: an initialised variable (.data) and a zero one (.bss). */
static volatile uint32_t kg_data_word = 0x5A17C0DEu;
static volatile uint32_t kg_bss_word;

static char line[4096];
static unsigned line_len;

static void flush(void)
{
    line[line_len] = '\0';
    sh_write0(line);
    line_len = 0;
}

static void put_char(char c)
{
    if (line_len + 2u >= sizeof line) {
        flush();
    }
    line[line_len++] = c;
    if (c == '\n') {
        flush();
    }
}

static void put_str(const char *s)
{
    while (*s != '\0') {
        put_char(*s++);
    }
}

static void put_uint(unsigned long v)
{
    char digits[24];
    int k = 0;
    do {
        digits[k++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v != 0u);
    while (k > 0) {
        put_char(digits[--k]);
    }
}

static void put_int(long v)
{
    if (v < 0) {
        put_char('-');
        put_uint((unsigned long)(-(v + 1)) + 1u);
    } else {
        put_uint((unsigned long)v);
    }
}

static void put_hex(uint64_t v, int ndigits)
{
    static const char hexdigits[] = "0123456789abcdef";
    int k;
    for (k = ndigits - 1; k >= 0; --k) {
        put_char(hexdigits[(v >> (4 * k)) & 0xFu]);
    }
}

/* The exact value: the bit pattern of x, most significant digit first. */
static void put_real(kg_real x)
{
    put_char(' ');
    if (sizeof x == 8) {
        uint64_t bits;
        memcpy(&bits, &x, sizeof bits);
        put_hex(bits, 16);
    } else {
        uint32_t bits;
        memcpy(&bits, &x, sizeof bits);
        put_hex(bits, 8);
    }
}

static void put_reals(const kg_real *x, int n)
{
    int k;
    for (k = 0; k < n; ++k) {
        put_real(x[k]);
    }
}

/* Stack high-water mark: fill KG_PAINT_BYTES below the caller's stack pointer with a
 * pattern, make the call, find the lowest word that changed. */
#define KG_PAINT_BYTES 32768u
#define KG_PAINT_GAP 32u /* left alone just below sp: paint()'s own frame (a leaf) */
#define KG_PAINT_WORD 0xC5A5C5A5u
#define KG_SP(var) __asm__ volatile("mov %0, sp" : "=r"(var))

static __attribute__((noinline)) void paint(uintptr_t sp)
{
    volatile uint32_t *p = (volatile uint32_t *)(sp - KG_PAINT_BYTES);
    volatile uint32_t *end = (volatile uint32_t *)(sp - KG_PAINT_GAP);
    while (p < end) {
        *p++ = KG_PAINT_WORD;
    }
}

static __attribute__((noinline)) unsigned long used(uintptr_t sp)
{
    const volatile uint32_t *p = (const volatile uint32_t *)(sp - KG_PAINT_BYTES);
    const volatile uint32_t *end = (const volatile uint32_t *)(sp - KG_PAINT_GAP);
    while (p < end && *p == KG_PAINT_WORD) {
        ++p;
    }
    return (unsigned long)(sp - (uintptr_t)p);
}

static void put_stack(const char *name, unsigned long bytes)
{
    put_str("STACK ");
    put_str(name);
    put_char(' ');
    put_uint(bytes);
    put_char('\n');
}

static void run_qfns(void)
{
    kg_real out[KG_QFN_MAXOUT];
    int f, c;
    uintptr_t sp;
    unsigned long deepest, u;
    for (f = 0; f < KG_NQFN; ++f) {
        deepest = 0;
        for (c = 0; c < KG_NQCASE; ++c) {
            KG_SP(sp);
            paint(sp);
            kg_qfns[f].call(kg_qcases[c], out);
            u = used(sp);
            deepest = u > deepest ? u : deepest;
            put_str("Q ");
            put_str(kg_qfns[f].name);
            put_char(' ');
            put_int(c);
            put_reals(out, kg_qfns[f].nout);
            put_char('\n');
        }
        put_stack(kg_qfns[f].name, deepest);
    }
}

#if KG_HAVE_IKINE
static void run_ikine(void)
{
    kg_real q[KG_NSOL * KG_NQ];
    int c, n, ret;
    unsigned config;
    uintptr_t sp;
    unsigned long deep_ik = 0, deep_ikc = 0, deep_tv = 0, u;
    for (c = 0; c < KG_NTARGET; ++c) {
        put_str("TV ");
        put_int(c);
        put_char(' ');
        KG_SP(sp);
        paint(sp);
        ret = kg_target_valid(kg_targets[c]);
        u = used(sp);
        deep_tv = u > deep_tv ? u : deep_tv;
        put_int(ret);
        put_char('\n');
        paint(sp);
        n = kg_ikine(kg_targets[c], q);
        u = used(sp);
        deep_ik = u > deep_ik ? u : deep_ik;
        put_str("IK ");
        put_int(c);
        put_char(' ');
        put_int(n);
        put_reals(q, KG_NSOL * KG_NQ);
        put_char('\n');
        for (config = 0; config < (unsigned)KG_NSOL; ++config) {
            paint(sp);
            ret = kg_ikine_config(kg_targets[c], config, q);
            u = used(sp);
            deep_ikc = u > deep_ikc ? u : deep_ikc;
            put_str("IKC ");
            put_int(c);
            put_char(' ');
            put_uint(config);
            put_char(' ');
            put_int(ret);
            put_reals(q, KG_NQ);
            put_char('\n');
        }
    }
    put_stack("target_valid", deep_tv);
    put_stack("ikine", deep_ik);
    put_stack("ikine_config", deep_ikc);
}
#endif

#if KG_HAVE_IKINE_NUM
static void run_ikine_num(void)
{
    kg_real q[KG_NQ];
    kg_real residual;
    int c, status;
    uintptr_t sp;
    unsigned long deepest = 0, u;
    for (c = 0; c < KG_NNUMTARGET; ++c) {
        KG_SP(sp);
        paint(sp);
        status = kg_ikine_num(kg_numtargets[c], q, &residual);
        u = used(sp);
        deepest = u > deepest ? u : deepest;
        put_str("IKN ");
        put_int(c);
        put_char(' ');
        put_int(status);
        put_reals(q, KG_NQ);
        put_real(residual);
        put_char('\n');
    }
    put_stack("ikine_num", deepest);
}
#endif

int main(void)
{
    int startup_ok = kg_data_word == 0x5A17C0DEu && kg_bss_word == 0u;
    put_str("BEGIN " KG_MODEL " ");
    put_uint((unsigned long)sizeof(kg_real));
    put_char('\n');
    put_str(startup_ok ? "STARTUP ok\n" : "STARTUP bad\n");
    run_qfns();
#if KG_HAVE_IKINE
    run_ikine();
#endif
#if KG_HAVE_IKINE_NUM
    run_ikine_num();
#endif
    put_str("END\n");
#ifdef KG_EXIT_STATUS
    return KG_EXIT_STATUS;
#else
    return startup_ok ? 0 : 1;
#endif
}
