/* Minimal Cortex-M startup for the MPS2 images (mps2-an500 Cortex-M7, mps2-an386 Cortex-M4F).
 *
 * Reset: enable the FPU (CPACR: full access to CP10/CP11) before any floating-point
 * instruction can run, copy .data from its load address, zero .bss, run the static
 * constructors, open newlib's semihosting handles (librdimon), call main() and hand its
 * return value to the host as the exit status (semihosting SYS_EXIT_EXTENDED: the plain
 * A32/T32 SYS_EXIT cannot carry a status, QEMU would report 0 for any code).
 * Faults (NMI, HardFault, MemManage, BusFault, UsageFault) and any unexpected interrupt
 * print one line through semihosting and exit with status 3, so the test sees them. */
#include <stdint.h>
#include <stdio.h>

extern uint32_t __data_load, __data_start, __data_end, __bss_start__, __bss_end__, __stack_top;
extern int main(void);
extern void initialise_monitor_handles(void);
extern void __libc_init_array(void);

void Reset_Handler(void);
void Fault_Handler(void);
void Unexpected_Handler(void);
void quav_semihost_exit(int status) __attribute__((noreturn));

enum { kSysWrite0 = 0x04, kSysExitExtended = 0x20, kAdpStoppedApplicationExit = 0x20026 };

static inline uint32_t semihost_call(uint32_t op, const void* arg) {
  register uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void quav_semihost_exit(int status) {
  const uint32_t block[2] = {kAdpStoppedApplicationExit, (uint32_t)status};
  semihost_call(kSysExitExtended, block);
  for (;;) {
  }
}

/* The reset handler is assembly up to the FPU enable: the C code after it may use VFP
 * registers (the hard-float ABI lets the compiler move data through them). */
__attribute__((naked, noreturn)) void Reset_Handler(void) {
  __asm__ volatile(
      "ldr r0, =0xE000ED88\n"  /* CPACR */
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n" /* CP10, CP11: full access */
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "b reset_c\n"
      ".ltorg\n");
}

__attribute__((noreturn, used)) void reset_c(void) {
  const uint32_t* src = &__data_load;
  for (uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (uint32_t* dst = &__bss_start__; dst < &__bss_end__;) *dst++ = 0;
  __libc_init_array();
  initialise_monitor_handles();
  const int status = main();
  fflush(stdout);
  quav_semihost_exit(status);
}

/* newlib's __libc_init_array calls _init (crti.o's, left out with -nostartfiles): the
 * constructors are all in .init_array, so there is nothing to do. */
void _init(void) {}
void _fini(void) {}

static void fault_exit(const char* what) {
  semihost_call(kSysWrite0, what);
  quav_semihost_exit(3);
}

void Fault_Handler(void) { fault_exit("FAULT: processor fault (HardFault/MemManage/BusFault/UsageFault/NMI)\n"); }
void Unexpected_Handler(void) { fault_exit("FAULT: unexpected exception or interrupt\n"); }

/* Vector table: initial SP, reset, NMI, HardFault, MemManage, BusFault, UsageFault,
 * 4 reserved, SVCall, DebugMonitor, reserved, PendSV, SysTick, then 32 IRQs. */
typedef void (*vector_t)(void);
__attribute__((section(".vectors"), used)) const vector_t quav_vectors[16 + 32] = {
    (vector_t)(uintptr_t)&__stack_top,
    Reset_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    0, 0, 0, 0,
    Unexpected_Handler,
    Unexpected_Handler,
    0,
    Unexpected_Handler,
    Unexpected_Handler,
    [16 ... 47] = Unexpected_Handler,
};
