/* lslam convert / lslam replay (tools/replay.c). */
#ifndef LSLAM_TOOLS_REPLAY_H
#define LSLAM_TOOLS_REPLAY_H

#include <stdio.h>

#include <lcm/eventlog.h>

#include "can/can_odom.h"
#include "conf.h"
#include "log.h"
#include "pipeline.h"
#include "run.h"
#include "mapfile.h"

typedef struct {
    size_t frames, lidar, features;
} convert_info_t;

/* The LCM event log read with LCM's own reader, checked: that reader returns NULL alike at the
 * end of the file, at a last event cut short and at bytes that are no event, and skips bytes
 * before an event's sync word without a word. lcm_next() compares the file's position before and
 * after each event with the event's size: 1 with *ev, 0 at the end of the file, -1 where the file
 * holds bytes that are not whole events (err: FILE: offset N: ...). */
typedef struct {
    lcm_eventlog_t *log;
    const char *path;
    long size;     /* the file's size */
    size_t events; /* events read */
    long last_at;  /* the offset of the last event read */
} lcm_in_t;
int replay_lcm_next(lcm_in_t *in, lcm_eventlog_event_t **ev, char *err, size_t errlen);

/* the LCM channel of the drive's settings (lslam_msg.drive_t) */
#define LSLAM_DRIVE_CHANNEL "LSLAM_DRIVE"

/* the settings of drive g as a configuration's lines (conf_write_drive: what its drive_t
 * carries); 0 with *text (free it), or -1 */
int drive_text(const drive_log_t *g, char **text);

/* write drive g as a candump log (odometry as the DBC's frames) and an LCM event log: first its
 * settings (drive_t, from `source`: a dataset's or a log's name), then the scans with raw laser as
 * planar_lidar_t, the others as features_t; 0, or -1 with err */
int convert_log(const drive_log_t *g, const char *source, const char *can_path, const char *lcm_path,
                const char *iface, const char *lidar_ch, const char *feat_ch, convert_info_t *info, char *err,
                size_t errlen);

typedef struct {
    const char *can_path, *lcm_path;
    const char *lidar_channel, *features_channel;
    lslam_params_t prm;
    uint64_t seed;
    double start[3];
    int64_t window_us;
    lslam_detector_t detector;
    const char *drive_channel; /* the drive's settings (drive_t; counted, not fed), or NULL */
    int realtime;
    FILE *trajectory; /* TUM after every scan (optional) */
    FILE *trace;      /* --trace: the particle set after every scan (run_trace_line; optional) */
    const keep_opts_t *keep;  /* its map (--map) to start every particle on, or NULL */
} replay_opts_t;

typedef struct {
    lslam_can_odom_counters_t can;
    lslam_pipeline_counters_t pipeline;
    lslam_runner_counters_t runner;
    size_t lcm_events, lcm_bad, lcm_other, lcm_drive;
    uint32_t filter_refused;
    char input_error[512]; /* "" or where the LCM log stopped being whole (a log cut short): the
                              run covers the events before it and must still fail */
} replay_info_t;

/* the drive's settings recorded in an LCM log (its first drive_t on channel): 1 with *lc (a live
 * configuration's, its defaults where the record is silent) and the record's source, 0 when the
 * log has none, -1 with err (a record that does not decode or whose settings are refused: the
 * error names the event) */
int replay_find_drive(const char *lcm_path, const char *channel, live_conf_t *lc, char *source, size_t source_cap,
                      char *err, size_t errlen);

/* A replay's checkpoint (lslam replay --checkpoint-every N --checkpoint F; --resume F; both
 * dimensions): "LSRP", u32 1, u32 the dimension (2, 3), u32 the state's bytes, the replay's state
 * (its logs' places, its pipeline, its counters: this build's bytes), then the filter's checkpoint
 * and the runner's (include/lslam/checkpoint.h), each after its u32 length.
 * replay_ckpt_frame: the buffer (malloc'd, *len bytes) with the header and the state in place and
 * *fck, *rck where the two checkpoints go (lf, lr bytes); NULL when out of memory.
 * replay_ckpt_parts: a checkpoint's state copied to st and its two parts found: 0, or -1 with err.
 * replay_ckpt_save: the state st and the filter f and runner r of the dimension (2: lslam_filter_t
 * and lslam_runner_t, 3: the 6-DoF ones) to path through a renamed .tmp: 0, or -1 with err.
 * replay_ckpt_load: a checkpoint into st, f and r (the runner attached to f), refused when it is
 * not the kind and particle count f was set up with: 0, or -1 with err */
uint8_t *replay_ckpt_frame(uint32_t dim, const void *st, size_t st_len, size_t lf, size_t lr, uint8_t **fck,
                           uint8_t **rck, size_t *len);
int replay_ckpt_parts(const uint8_t *b, size_t len, uint32_t dim, void *st, size_t st_len, const uint8_t **fck,
                      size_t *lf, const uint8_t **rck, size_t *lr, char *err, size_t errlen);
int replay_ckpt_save(const char *path, uint32_t dim, const void *st, size_t st_len, const void *f, const void *r,
                     char *err, size_t errlen);
int replay_ckpt_load(const uint8_t *b, size_t len, uint32_t dim, void *st, size_t st_len, void *f, void *r, char *err,
                     size_t errlen);

/* the two logs through the live process's pipeline and runner, in arrival order */
int replay_logs(const replay_opts_t *o, lslam_filter_t *f, run_result_t *res, replay_info_t *info, char *err,
                size_t errlen);

int cmd_convert(int argc, char **argv);
int cmd_replay(int argc, char **argv);

#endif
