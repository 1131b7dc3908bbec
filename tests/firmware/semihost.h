/* Minimal ARM semihosting for the firmware tests (Cortex-M, `bkpt 0xab`).
 * QEMU: -semihosting-config enable=on,target=native. */
#ifndef KG_SEMIHOST_H
#define KG_SEMIHOST_H

/* Write a NUL-terminated string to the host's stdout (SYS_WRITE0). */
void sh_write0(const char *s);

/* End the program with `status` as QEMU's exit status (SYS_EXIT_EXTENDED with
 * ADP_Stopped_ApplicationExit; the A32/T32 SYS_EXIT cannot carry a status). */
void sh_exit(int status) __attribute__((noreturn));

#endif /* KG_SEMIHOST_H */
