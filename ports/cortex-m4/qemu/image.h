/* What the two test images share (replay_main.c, replay3_main.c): reading the drive file through
 * semihosting, and the step timer: on the target the SysTick counter
 * (processor clock, 24 bits, counting down); under qemu-system-arm -icount shift=0 one instruction
 * takes 1 ns of virtual time and the 25 MHz SysTick counts one tick per 40 instructions, which
 * ticks_calibration() measures. On the host every count is 0 (the host build compares estimates
 * only). */
#ifndef LSLAM_QEMU_IMAGE_H
#define LSLAM_QEMU_IMAGE_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#if defined(__arm__)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static inline void ticks_start(void)
{
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* processor clock, enabled, no interrupt */
}
static inline uint32_t ticks_now(void)
{
    return SYST_CVR; /* counts down, 24 bits */
}
static inline uint32_t ticks_since(uint32_t t0)
{
    return (t0 - ticks_now()) & 0xFFFFFFu;
}
/* the ticks of a loop of exactly 2 000 000 instructions (subs + bne, 10^6 times): the scale */
static inline uint32_t ticks_calibration(void)
{
    uint32_t n = 1000000u;
    const uint32_t t0 = ticks_now();
    __asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    return ticks_since(t0);
}
#else
static inline void ticks_start(void) {}
static inline uint32_t ticks_now(void)
{
    return 0u;
}
static inline uint32_t ticks_since(uint32_t t0)
{
    (void)t0;
    return 0u;
}
#endif

static inline int image_read(FILE *fp, void *p, size_t n)
{
    return fread(p, 1, n, fp) == n;
}

/* the drive file, its 5-byte magic checked; NULL after saying why */
static inline FILE *image_open(const char *name, const char *magic)
{
    FILE *fp = fopen(name, "rb");
    char m[5];
    if (fp == NULL || !image_read(fp, m, 5) || memcmp(m, magic, 5) != 0) {
        printf("error: cannot open %s or it is not an %.5s file\n", name, magic);
        if (fp != NULL) {
            fclose(fp);
        }
        return NULL;
    }
    return fp;
}

/* the steps' ticks file on the target, its first line the calibration; NULL on the host (and
 * ticks started either way) */
static inline FILE *image_steps_open(const char *name)
{
    FILE *steps = NULL;
#if defined(__arm__)
    steps = fopen(name, "w");
#else
    (void)name;
#endif
    ticks_start();
#if defined(__arm__)
    if (steps != NULL) {
        fprintf(steps, "# calibration: %lu ticks for 2000000 instructions\n", (unsigned long)ticks_calibration());
    }
#endif
    return steps;
}

#endif
