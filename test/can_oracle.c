/* The CAN decoder and encoder against cantools (test/can_oracle.py): decodes the frames cantools
 * encoded and compares every value; writes frames with the C encoder for cantools to decode.
 *   can_oracle check FILE     TAP line: every frame of FILE decoded to cantools' values
 *   can_oracle write N OUT     N odometry samples as frames, 'ID HEXDATA SPEED STEER' lines */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can/can_odom.h"
#include "gen/vehicle_can.h"
#include "lslam/rng.h"

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "check") == 0) {
        FILE *fp = fopen(argv[2], "r");
        if (fp == NULL) return 2;
        unsigned id;
        char hex[17];
        double v, s;
        int c, ok;
        size_t n = 0, bad = 0;
        lslam_can_odom_t d;
        lslam_can_odom_init(&d, 0);
        int64_t t = 0;
        while (fscanf(fp, "%x %16s %lf %lf %d %d", &id, hex, &v, &s, &c, &ok) == 6) {
            lslam_can_frame_t f = {id, 8, {0}};
            for (int b = 0; b < 8; b++) {
                unsigned x;
                sscanf(hex + 2 * b, "%2x", &x);
                f.data[b] = (uint8_t)x;
            }
            n++;
            /* the generated unpack against cantools' values, field by field */
            if (id == VEHICLE_CAN_WHEEL_SPEED_FRAME_ID) {
                struct vehicle_can_wheel_speed_t m;
                vehicle_can_wheel_speed_unpack(&m, f.data, 8);
                if (m.speed_rear_left != (float)v || m.counter != c || m.valid != ok) bad++;
            } else {
                struct vehicle_can_steering_t m;
                vehicle_can_steering_unpack(&m, f.data, 8);
                if (m.steering_angle != (float)s || m.counter != c || m.valid != ok) bad++;
            }
            /* and through the decoder: a valid steering frame then a valid speed frame give (v, s) */
            lslam_can_sample_t out;
            const lslam_can_result_t r = lslam_can_odom_decode(&d, &f, t += 1000, &out);
            if (ok && id == VEHICLE_CAN_WHEEL_SPEED_FRAME_ID && r == LSLAM_CAN_SAMPLE &&
                (out.v_mps != (float)v || out.steer_rad != (float)s))
                bad++;
            if (!ok && r != LSLAM_CAN_REFUSED) bad++;
        }
        fclose(fp);
        printf("%s 1 - %zu frames cantools encoded decode to its values (%zu wrong)\n",
               (bad == 0 && n > 0) ? "ok" : "not ok", n, bad);
        return bad != 0 || n == 0;
    }
    if (argc == 4 && strcmp(argv[1], "write") == 0) {
        FILE *fp = fopen(argv[3], "w");
        if (fp == NULL) return 2;
        lslam_rng_t rng;
        lslam_rng_seed(&rng, 7);
        uint8_t counter[2] = {0, 0};
        for (int i = 0; i < atoi(argv[2]); i++) {
            const float v = 100.0f * lslam_rng_uniform(&rng) - 50.0f;
            const float s = 2.4f * lslam_rng_uniform(&rng) - 1.2f;
            lslam_can_frame_t a, b;
            if (lslam_can_odom_encode(v, s, counter, &a, &b) != 0) continue;
            const lslam_can_frame_t *fr[2] = {&a, &b};
            for (int k = 0; k < 2; k++) {
                fprintf(fp, "%x ", (unsigned)fr[k]->id);
                for (int q = 0; q < 8; q++) fprintf(fp, "%02x", fr[k]->data[q]);
                fprintf(fp, " %.9g %.9g\n", (double)v, (double)s);
            }
        }
        return fclose(fp) != 0;
    }
    return 2;
}
