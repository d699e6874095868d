/* Start-up of the test image on the emulated MPS2 AN386: the vector table, a reset handler that
 * enables the FPU, copies .data, zeroes .bss, opens the semihosting channel and runs main. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
extern void initialise_monitor_handles(void);
void reset_handler(void);
void default_handler(void);
void _init(void);
void _fini(void);

void _init(void) {}
void _fini(void) {}

void default_handler(void)
{
    exit(99); /* a fault: the test sees status 99 */
}

__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack), reset_handler, default_handler, default_handler, default_handler,
    default_handler, default_handler, 0, 0, 0, 0, default_handler, default_handler, 0, default_handler,
    default_handler};

void reset_handler(void)
{
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20; /* CP10, CP11: the FPU */
    __asm volatile("dsb\n\tisb");
    for (uint32_t *s = &_sidata, *d = &_sdata; d < &_edata;) *d++ = *s++;
    for (uint32_t *d = &_sbss; d < &_ebss;) *d++ = 0u;
    initialise_monitor_handles();
    exit(main());
}
