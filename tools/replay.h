/* lslam convert / lslam replay (tools/replay.c). */
#ifndef LSLAM_TOOLS_REPLAY_H
#define LSLAM_TOOLS_REPLAY_H

#include <stdio.h>

#include "can/can_odom.h"
#include "log.h"
#include "pipeline.h"
#include "run.h"

typedef struct {
    size_t frames, lidar, features;
} convert_info_t;

/* write drive g as a candump log (odometry as the DBC's frames) and an LCM event log (scans
 * with raw laser as planar_lidar_t, the others as features_t); 0, or -1 with err */
int convert_log(const drive_log_t *g, const char *can_path, const char *lcm_path, const char *iface,
                const char *lidar_ch, const char *feat_ch, convert_info_t *info, char *err, size_t errlen);

typedef struct {
    const char *can_path, *lcm_path;
    const char *lidar_channel, *features_channel;
    lslam_params_t prm;
    uint64_t seed;
    double start[3];
    int64_t window_us;
    lslam_detector_t detector;
    int realtime;
    FILE *trajectory; /* TUM after every scan (optional) */
} replay_opts_t;

typedef struct {
    lslam_can_odom_counters_t can;
    lslam_pipeline_counters_t pipeline;
    lslam_runner_counters_t runner;
    size_t lcm_bad, lcm_other;
    uint32_t filter_refused;
} replay_info_t;

/* the two logs through the live process's pipeline and runner, in arrival order */
int replay_logs(const replay_opts_t *o, lslam_filter_t *f, run_result_t *res, replay_info_t *info, char *err,
                size_t errlen);

int cmd_convert(int argc, char **argv);
int cmd_replay(int argc, char **argv);

#endif
