/**
 * @file gpio.h
 * @brief GPIO for the live process (libgpiod, v1 API): an output line pulsed high for each filter
 *        step (its timing on a scope), and an optional input line whose rising edges trigger the
 *        step (a sensor's sync pulse). A missing chip or line is a clear error at start-up.
 */
#ifndef LSLAM_GPIO_H
#define LSLAM_GPIO_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct gpiod_chip;
struct gpiod_line;

typedef struct {
    struct gpiod_chip *chip;
    struct gpiod_line *step;    /**< output, or NULL */
    struct gpiod_line *trigger; /**< rising-edge input, or NULL */
    uint32_t edges;             /**< trigger edges read */
} lslam_gpio_t;

/** Open chip (a name such as "gpiochip0", or a path) and request the lines (-1: none). 0, or -1
 *  with err naming the chip or line and why. */
int lslam_gpio_open(lslam_gpio_t *g, const char *chip, int step_line, int trigger_line, char *err, size_t errlen);

/** The step line's level (no-op without one). 0, or -1 when the line refused it. */
int lslam_gpio_step(lslam_gpio_t *g, int level);

/** The fd to poll for trigger edges, or -1 without a trigger line. */
int lslam_gpio_trigger_fd(const lslam_gpio_t *g);

/** Read one trigger edge: 1 (its time in *t_us, the kernel's event clock), -1 on error. */
int lslam_gpio_trigger_read(lslam_gpio_t *g, int64_t *t_us);

void lslam_gpio_close(lslam_gpio_t *g);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_GPIO_H */
