/* Arm MPS2 FPGA image AN500 (Cortex-M7), as modelled by `qemu-system-arm -M mps2-an500`:
 * ZBT SSRAM1 at 0x00000000 (4 MB, code; the vector table is read from address 0) and
 * ZBT SSRAM2&3 at 0x20000000 (4 MB, data, bss and stack). (The 16 MB PSRAM at
 * 0x60000000 is not used.) */
MEMORY
{
    CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
    RAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
INCLUDE sections.ld
