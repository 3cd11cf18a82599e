/* Sections shared by the MPS2 images: code and read-only data in CODE, .data copied
 * from CODE to SRAM by the reset handler, .bss zeroed by it, the newlib heap (printf's
 * buffers only: quavctl never allocates) above .bss, and a 64 KB stack at the top of
 * SRAM. The stack is large on purpose: the harness measures how much of it a call uses
 * (platform_mcu.cpp paints it), so it must not overflow while it measures. */
ENTRY(Reset_Handler)

__stack_size = 64K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init)) KEEP(*(.fini))
    . = ALIGN(4);
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > CODE

  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array)) PROVIDE_HIDDEN(__preinit_array_end = .); } > CODE
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array)) PROVIDE_HIDDEN(__init_array_end = .); } > CODE
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array)) PROVIDE_HIDDEN(__fini_array_end = .); } > CODE

  . = ALIGN(4);
  __data_load = .;
  .data : AT(__data_load)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > SRAM

  .bss (NOLOAD) :
  {
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > SRAM

  end = .;            /* newlib's _sbrk: the heap starts here */
  PROVIDE(_end = .);

  __stack_top = ORIGIN(SRAM) + LENGTH(SRAM);
  __stack_limit = __stack_top - __stack_size;
  ASSERT(end <= __stack_limit, "SRAM: .data + .bss overlap the stack")
}
