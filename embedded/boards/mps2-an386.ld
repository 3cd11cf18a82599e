/* Arm MPS2 AN386 (Cortex-M4F) as QEMU's mps2-an386 models it (hw/arm/mps2.c):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MB   (code; the vector table at 0)
 *   0x01000000 .. 0x01003fff  block RAM, 16 KB (unused here)
 *   0x20000000 .. 0x203fffff  ZBT SSRAM 2&3, 4 MB (data, heap, stack)
 *   0x21000000 .. 0x21ffffff  PSRAM, 16 MB (unused here)
 * QEMU loads the ELF into SSRAM1 and boots from the vector table at 0. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  SRAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
INCLUDE sections.ld
