/* Copies the events FROM .. TO - 1 (by their order) of an LCM event log into another, unchanged:
 * a drive cut in two, as a vehicle that is switched off and on again records it. Used by
 * test/live.sh. Exit 0, or 2 on bad arguments or files. */
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: lcmlog_cut IN OUT FROM TO\n");
        return 2;
    }
    const long from = atol(argv[3]), to = atol(argv[4]);
    lcm_eventlog_t *in = lcm_eventlog_create(argv[1], "r");
    lcm_eventlog_t *out = in != NULL ? lcm_eventlog_create(argv[2], "w") : NULL;
    if (in == NULL || out == NULL) {
        if (in != NULL) lcm_eventlog_destroy(in);
        return 2;
    }
    long k = 0;
    int rc = 0;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(in)) != NULL) {
        if (k >= from && k < to && lcm_eventlog_write_event(out, ev) != 0) rc = 2;
        lcm_eventlog_free_event(ev);
        k++;
    }
    lcm_eventlog_destroy(in);
    lcm_eventlog_destroy(out);
    return rc;
}
