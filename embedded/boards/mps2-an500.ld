/* Arm MPS2 AN500 (Cortex-M7) as QEMU's mps2-an500 models it (hw/arm/mps2.c):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MB   (code; the vector table at 0)
 *   0x20000000 .. 0x203fffff  ZBT SSRAM 2&3, 4 MB (data, heap, stack)
 *   0x60000000 .. 0x60ffffff  PSRAM, 16 MB (unused here)
 * QEMU loads the ELF into SSRAM1 and boots from the vector table at 0. */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  SRAM (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
INCLUDE sections.ld
