/* Sections of the firmware test images, shared by the per-board scripts (which define
 * the CODE and RAM regions and then INCLUDE this file). */
ENTRY(reset_handler)

_stack_size = 0x10000;

SECTIONS
{
    .text :
    {
        KEEP(*(.isr_vector))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > CODE

    .data : ALIGN(4)
    {
        _sdata = .;
        *(.data .data.*)
        . = ALIGN(4);
        _edata = .;
    } > RAM AT > CODE
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        _sbss = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        _ebss = .;
    } > RAM

    /* The stack: the top of RAM, at least _stack_size free. */
    _estack = ORIGIN(RAM) + LENGTH(RAM);
    ASSERT(_ebss + _stack_size <= _estack, "RAM overflow: no room for the stack")
    end = _ebss;

    /DISCARD/ : { *(.init) *(.fini) }
}
