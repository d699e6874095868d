/* GPIO through libgpiod v1 (gpio.h). */
#include "gpio.h"

#include <errno.h>
#include <gpiod.h>
#include <stdio.h>
#include <string.h>

#define CONSUMER "lslam"

int lslam_gpio_open(lslam_gpio_t *g, const char *chip, int step_line, int trigger_line, char *err, size_t errlen)
{
    memset(g, 0, sizeof(*g));
    g->chip = strchr(chip, '/') != NULL ? gpiod_chip_open(chip) : gpiod_chip_open_by_name(chip);
    if (g->chip == NULL) {
        snprintf(err, errlen, "GPIO chip '%s': %s", chip, strerror(errno));
        return -1;
    }
    if (step_line >= 0) {
        g->step = gpiod_chip_get_line(g->chip, (unsigned)step_line);
        if (g->step == NULL || gpiod_line_request_output(g->step, CONSUMER, 0) != 0) {
            snprintf(err, errlen, "GPIO chip '%s' line %d (step output): %s", chip, step_line, strerror(errno));
            lslam_gpio_close(g);
            return -1;
        }
    }
    if (trigger_line >= 0) {
        g->trigger = gpiod_chip_get_line(g->chip, (unsigned)trigger_line);
        if (g->trigger == NULL || gpiod_line_request_rising_edge_events(g->trigger, CONSUMER) != 0) {
            snprintf(err, errlen, "GPIO chip '%s' line %d (trigger input): %s", chip, trigger_line, strerror(errno));
            g->trigger = NULL;
            lslam_gpio_close(g);
            return -1;
        }
    }
    return 0;
}

int lslam_gpio_step(lslam_gpio_t *g, int level)
{
    if (g->step == NULL) return 0;
    return gpiod_line_set_value(g->step, level) == 0 ? 0 : -1;
}

int lslam_gpio_trigger_fd(const lslam_gpio_t *g)
{
    return g->trigger != NULL ? gpiod_line_event_get_fd(g->trigger) : -1;
}

int lslam_gpio_trigger_read(lslam_gpio_t *g, int64_t *t_us)
{
    struct gpiod_line_event ev;
    if (g->trigger == NULL || gpiod_line_event_read(g->trigger, &ev) != 0) return -1;
    *t_us = (int64_t)ev.ts.tv_sec * 1000000 + ev.ts.tv_nsec / 1000;
    g->edges++;
    return 1;
}

void lslam_gpio_close(lslam_gpio_t *g)
{
    if (g->step != NULL) gpiod_line_release(g->step);
    if (g->trigger != NULL) gpiod_line_release(g->trigger);
    if (g->chip != NULL) gpiod_chip_close(g->chip);
    memset(g, 0, sizeof(*g));
}
