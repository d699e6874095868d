/* The GPIO port through fakes of libgpiod (linked with -Wl,--wrap=gpiod_...: these machines have
 * no GPIO chip): the lines requested with the right directions, the step line's levels, the trigger
 * edges read with their time, a missing line a clear error that releases what was taken. The
 * real missing-chip error is in test/live.sh. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <errno.h>
#include <gpiod.h>
#include <string.h>

#include "linux/gpio.h"

static int g_chip_opened, g_chip_closed, g_released, g_out_req, g_edge_req, g_levels[8], g_n_levels;
static struct gpiod_chip *g_fake_chip = (struct gpiod_chip *)0x1000;
static char g_lines[1024];
#define LINE(off) ((struct gpiod_line *)(void *)&g_lines[(off)])
static unsigned g_missing_line = 999;

struct gpiod_chip *__wrap_gpiod_chip_open_by_name(const char *name);
struct gpiod_chip *__wrap_gpiod_chip_open_by_name(const char *name)
{
    if (strcmp(name, "gpiochip0") != 0) {
        errno = ENOENT;
        return NULL;
    }
    g_chip_opened++;
    return g_fake_chip;
}
struct gpiod_chip *__wrap_gpiod_chip_open(const char *path);
struct gpiod_chip *__wrap_gpiod_chip_open(const char *path)
{
    return __wrap_gpiod_chip_open_by_name(strcmp(path, "/dev/gpiochip0") == 0 ? "gpiochip0" : path);
}
void __wrap_gpiod_chip_close(struct gpiod_chip *c);
void __wrap_gpiod_chip_close(struct gpiod_chip *c)
{
    assert_ptr_equal(c, g_fake_chip);
    g_chip_closed++;
}
struct gpiod_line *__wrap_gpiod_chip_get_line(struct gpiod_chip *c, unsigned off);
struct gpiod_line *__wrap_gpiod_chip_get_line(struct gpiod_chip *c, unsigned off)
{
    assert_ptr_equal(c, g_fake_chip);
    if (off == g_missing_line) {
        errno = EINVAL;
        return NULL;
    }
    return LINE(off);
}
int __wrap_gpiod_line_request_output(struct gpiod_line *l, const char *consumer, int v);
int __wrap_gpiod_line_request_output(struct gpiod_line *l, const char *consumer, int v)
{
    assert_string_equal(consumer, "lslam");
    assert_int_equal(v, 0);
    (void)l;
    g_out_req++;
    return 0;
}
int __wrap_gpiod_line_request_rising_edge_events(struct gpiod_line *l, const char *consumer);
int __wrap_gpiod_line_request_rising_edge_events(struct gpiod_line *l, const char *consumer)
{
    (void)l;
    (void)consumer;
    g_edge_req++;
    return 0;
}
int __wrap_gpiod_line_set_value(struct gpiod_line *l, int v);
int __wrap_gpiod_line_set_value(struct gpiod_line *l, int v)
{
    (void)l;
    if (g_n_levels < 8) g_levels[g_n_levels++] = v;
    return 0;
}
int __wrap_gpiod_line_event_get_fd(struct gpiod_line *l);
int __wrap_gpiod_line_event_get_fd(struct gpiod_line *l)
{
    (void)l;
    return 42;
}
int __wrap_gpiod_line_event_read(struct gpiod_line *l, struct gpiod_line_event *ev);
int __wrap_gpiod_line_event_read(struct gpiod_line *l, struct gpiod_line_event *ev)
{
    (void)l;
    ev->ts.tv_sec = 12;
    ev->ts.tv_nsec = 345678000;
    ev->event_type = GPIOD_LINE_EVENT_RISING_EDGE;
    return 0;
}
void __wrap_gpiod_line_release(struct gpiod_line *l);
void __wrap_gpiod_line_release(struct gpiod_line *l)
{
    (void)l;
    g_released++;
}

static void reset(void)
{
    g_chip_opened = g_chip_closed = g_released = g_out_req = g_edge_req = g_n_levels = 0;
}

static void step_and_trigger_lines(void **state)
{
    (void)state;
    reset();
    lslam_gpio_t g;
    char err[200];
    assert_int_equal(lslam_gpio_open(&g, "gpiochip0", 17, 27, err, sizeof(err)), 0);
    assert_int_equal(g_out_req, 1);
    assert_int_equal(g_edge_req, 1);
    assert_ptr_equal(g.step, LINE(17));
    assert_ptr_equal(g.trigger, LINE(27));
    assert_int_equal(lslam_gpio_step(&g, 1), 0);
    assert_int_equal(lslam_gpio_step(&g, 0), 0);
    assert_int_equal(g_n_levels, 2);
    assert_int_equal(g_levels[0], 1);
    assert_int_equal(g_levels[1], 0);
    assert_int_equal(lslam_gpio_trigger_fd(&g), 42);
    int64_t t = 0;
    assert_int_equal(lslam_gpio_trigger_read(&g, &t), 1);
    assert_true(t == 12345678);
    assert_int_equal(g.edges, 1);
    lslam_gpio_close(&g);
    assert_int_equal(g_released, 2);
    assert_int_equal(g_chip_closed, 1);
    /* a path works as a name; without lines nothing is requested and stepping is a no-op */
    reset();
    assert_int_equal(lslam_gpio_open(&g, "/dev/gpiochip0", -1, -1, err, sizeof(err)), 0);
    assert_int_equal(g_out_req + g_edge_req, 0);
    assert_int_equal(lslam_gpio_step(&g, 1), 0);
    assert_int_equal(g_n_levels, 0);
    assert_int_equal(lslam_gpio_trigger_fd(&g), -1);
    lslam_gpio_close(&g);
}

static void missing_chip_or_line_is_a_clear_error(void **state)
{
    (void)state;
    reset();
    lslam_gpio_t g;
    char err[200];
    assert_int_equal(lslam_gpio_open(&g, "gpiochip7", 1, -1, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "GPIO chip 'gpiochip7'"));
    reset();
    assert_int_equal(lslam_gpio_open(&g, "gpiochip0", 5, (int)g_missing_line, err, sizeof(err)), -1);
    assert_non_null(strstr(err, "line 999 (trigger input)"));
    assert_int_equal(g_released, 1);    /* the step line taken before it is given back */
    assert_int_equal(g_chip_closed, 1); /* and the chip */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(step_and_trigger_lines),
        cmocka_unit_test(missing_chip_or_line_is_a_clear_error),
    };
    return cmocka_run_group_tests_name("gpio", tests, NULL, NULL);
}
