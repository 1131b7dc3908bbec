/* Minimal Cortex-M startup for the firmware tests: vector table, reset handler that
 * enables the FPU, copies .data from its load address, zeroes .bss, calls main and
 * exits through semihosting with main's return value. Every fault exits with 128 + the
 * exception number, so a crash is a failed run rather than a hang. */
#include "semihost.h"

/* Symbols of the linker script (tests/firmware/sections.ld). */
extern unsigned long _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];

int main(void);

#define CPACR (*(volatile unsigned long *)0xE000ED88ul)
#define SCB_ICSR (*(volatile unsigned long *)0xE000ED04ul)

/* External (the linker script's ENTRY); the core starts it from the vector table. */
void reset_handler(void) __attribute__((noreturn));
static void fault_handler(void);

void reset_handler(void)
{
    unsigned long *src = _sidata, *dst = _sdata;
    /* CP10 and CP11 full access before any floating-point instruction runs. */
    CPACR |= 0xFul << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    while (dst < _edata) {
        *dst++ = *src++;
    }
    for (dst = _sbss; dst < _ebss; ++dst) {
        *dst = 0;
    }
    sh_exit(main());
}

static void fault_handler(void)
{
    sh_write0("FAULT\n");
    sh_exit(128 + (int)(SCB_ICSR & 0x1FFu));
}

struct vector_table {
    unsigned long *initial_sp;
    void (*handler[15])(void);
};

__attribute__((section(".isr_vector"), used))
static const struct vector_table vectors = {
    _estack,
    {
        reset_handler,  /* 1 reset */
        fault_handler,  /* 2 NMI */
        fault_handler,  /* 3 HardFault */
        fault_handler,  /* 4 MemManage */
        fault_handler,  /* 5 BusFault */
        fault_handler,  /* 6 UsageFault */
        0, 0, 0, 0,     /* 7-10 reserved */
        fault_handler,  /* 11 SVCall */
        fault_handler,  /* 12 DebugMonitor */
        0,              /* 13 reserved */
        fault_handler,  /* 14 PendSV */
        fault_handler,  /* 15 SysTick */
    },
};
