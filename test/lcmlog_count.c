/* Counts the events of an LCM event log per channel, checking that every LSLAM_POSE decodes to a
 * finite pose, every LSLAM_STATUS to a status and every LSLAM_DRIVE to a drive's settings with a
 * vehicle or a 6-DoF drive's settings (lcm-gen's decoders). Prints "CHANNEL N" lines;
 * exit 1 when a pose or status does not decode. Then what the last messages said: "last pose T X
 * Y Z QW QX QY QZ", "last map T N", "status at the last map T LANDMARKS", how many maps carry
 * another count of landmarks than the status of their time ("maps against their status N, their
 * counts off K") and the last status's
 * counters "counter NAME VALUE". Used by test/live.sh on what lcm-logger wrote. */
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lslam_msg_drive_t.h"
#include "lslam_msg_map_t.h"
#include "lslam_msg_pose_t.h"
#include "lslam_msg_status_t.h"

int main(int argc, char **argv)
{
    if (argc != 2) return 2;
    lcm_eventlog_t *log = lcm_eventlog_create(argv[1], "r");
    if (log == NULL) return 2;
    char names[16][64];
    long counts[16];
    int nch = 0, bad = 0;
    long first_bad = -1;
    lslam_msg_pose_t last_pose;
    memset(&last_pose, 0, sizeof(last_pose));
    int64_t map_t = -1, status_lm_at_map = -1;
    long maps_checked = 0, maps_off = 0; /* maps against the status of their time (published after them) */
    int32_t map_n = -1;
    static char cname[64][64];
    static long long cval[64];
    int nc = 0;
    int32_t last_status_lm = -1;
    char first_ch[64] = "";
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        int k = 0;
        while (k < nch && strcmp(names[k], ev->channel) != 0) k++;
        if (k == nch && nch < 16) {
            snprintf(names[nch], sizeof(names[0]), "%s", ev->channel);
            counts[nch++] = 0;
        }
        if (k < 16) counts[k]++;
        if (strcmp(ev->channel, "LSLAM_POSE") == 0) {
            lslam_msg_pose_t p;
            if (lslam_msg_pose_t_decode(ev->data, 0, ev->datalen, &p) < 0 || !isfinite(p.pos[0]) ||
                fabs(p.orientation[0] * p.orientation[0] + p.orientation[1] * p.orientation[1] +
                     p.orientation[2] * p.orientation[2] + p.orientation[3] * p.orientation[3] - 1.0) > 1e-6)
                bad++;
            else {
                last_pose = p;
                lslam_msg_pose_t_decode_cleanup(&p);
            }
        } else if (strcmp(ev->channel, "LSLAM_STATUS") == 0) {
            lslam_msg_status_t s;
            if (lslam_msg_status_t_decode(ev->data, 0, ev->datalen, &s) < 0 || s.ncounters < 10)
                bad++;
            else {
                nc = s.ncounters < 64 ? s.ncounters : 64;
                for (int i = 0; i < nc; i++) {
                    snprintf(cname[i], sizeof(cname[i]), "%s", s.counter_names[i]);
                    cval[i] = (long long)s.counters[i];
                }
                last_status_lm = s.landmarks;
                if (s.utime == map_t) {
                    status_lm_at_map = s.landmarks;
                    maps_checked++;
                    maps_off += s.landmarks != map_n;
                }
                lslam_msg_status_t_decode_cleanup(&s);
            }
        } else if (strcmp(ev->channel, "LSLAM_DRIVE") == 0) {
            lslam_msg_drive_t d;
            if (lslam_msg_drive_t_decode(ev->data, 0, ev->datalen, &d) < 0)
                bad++;
            else {
                if (strstr(d.config, "wheelbase_m = ") == NULL && strncmp(d.config, "dof 6\n", 6) != 0) bad++;
                lslam_msg_drive_t_decode_cleanup(&d);
            }
        } else if (strcmp(ev->channel, "LSLAM_MAP") == 0) {
            lslam_msg_map_t m;
            if (lslam_msg_map_t_decode(ev->data, 0, ev->datalen, &m) < 0)
                bad++;
            else {
                map_t = m.utime;
                map_n = m.n;
                lslam_msg_map_t_decode_cleanup(&m);
            }
        }
        if (bad == 1 && first_bad < 0) {
            first_bad = (long)ev->eventnum;
            snprintf(first_ch, sizeof(first_ch), "%s", ev->channel);
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    if (bad != 0) fprintf(stderr, "%d events do not decode (first: event %ld on %s)\n", bad, first_bad, first_ch);
    for (int k = 0; k < nch; k++) printf("%s %ld\n", names[k], counts[k]);
    printf("last pose %lld %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", (long long)last_pose.utime, last_pose.pos[0],
           last_pose.pos[1], last_pose.pos[2], last_pose.orientation[0], last_pose.orientation[1],
           last_pose.orientation[2], last_pose.orientation[3]);
    printf("last map %lld %d\n", (long long)map_t, (int)map_n);
    printf("status at the last map %lld %lld\n", (long long)map_t, (long long)status_lm_at_map);
    printf("maps against their status %ld, their counts off %ld\n", maps_checked, maps_off);
    printf("last status landmarks %d\n", (int)last_status_lm);
    for (int i = 0; i < nc; i++) printf("counter %s %lld\n", cname[i], cval[i]);
    return bad != 0;
}
