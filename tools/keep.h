/* A filter's state beyond a run, on disk (host side): files read whole and written through a
 * renamed .tmp, map files, a run's checkpoint file, and the options of run and replay that keep
 * a filter's state (a map to start on, a global start, checkpoints, a resume, the map saved). */
#ifndef LSLAM_TOOLS_KEEP_H
#define LSLAM_TOOLS_KEEP_H

#include <stddef.h>
#include <stdint.h>

#include "cli.h"
#include "lslam/filter.h"
#include "lslam/filter3.h"

/* the whole file at path into *buf (malloc'd, *len bytes): 0, or -1 with err */
int file_read_all(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen);

/* len bytes to path.tmp, then renamed over path (a reader never sees half a file): 0, or -1 with err */
int file_write_atomic(const char *path, const uint8_t *b, size_t len, char *err, size_t errlen);

/* the whole file at path into *buf (malloc'd, *len bytes), checked as a map: 0, or -1 with err
 * naming the file and the cause (unreadable, or the map's refusal) */
int map_file_read(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen);

/* particle's map of f (planar / 6-DoF) written to path (through path.tmp: a reader never sees half
 * a map): 0, or -1 with err */
int map_file_write(const lslam_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen);
int map_file_write3(const lslam3_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen);

/* ---- a run's checkpoint file: "LSRN", u32 1, u64 the next step (planar: event) of the drive,
 * then the filter's checkpoint (include/lslam/checkpoint.h), either dimension ---------------- */
#define RUN_CKPT_HEAD 16u

/* the checkpoint of f (planar) or f3 (6-DoF; the other NULL) with the drive's next step, to path
 * through a renamed .tmp: 0, or -1 with err */
int run_checkpoint_write(const char *path, const lslam_filter_t *f, const lslam3_filter_t *f3, uint64_t next,
                         char *err, size_t errlen);

/* b (len bytes) as a run's checkpoint: 0 and *next, or -1 with err */
int run_checkpoint_check(const uint8_t *b, size_t len, uint64_t *next, char *err, size_t errlen);

/* ---- the options of run and replay that keep a filter's state beyond a run ------------------ */
typedef struct {
    uint8_t *map;               /* --map F: the file's bytes, checked as a map; NULL without */
    size_t map_len;
    uint8_t localise;           /* --localise (needs --map or --resume) */
    double spread_m;            /* --spread S: a global start over the start +- S m (0: none) */
    double spread_turn_rad;     /* --spread-heading DEG: the heading known within +- this (pi: unknown) */
    double spread_off[3];       /* --spread-off DX,DY[,DZ]: the region's centre off the start [m] */
    const char *checkpoint;     /* --checkpoint F, with --checkpoint-every N */
    unsigned checkpoint_every;
    uint8_t *resume;            /* --resume F: a run's checkpoint, checked as one; NULL without */
    size_t resume_len;
    uint64_t resume_next;       /* its next step */
    const char *save_map;       /* --save-map F */
} keep_opts_t;

#define KEEP_OPTS                                                                                                   \
    {"save-map", 1, "write the best particle's map at the end as a map file (docs/maps.md; lslam map show F)"},   \
    {"map", 1, "start every particle on this map file (its landmarks, covariances and ids)"},                     \
    {"localise", 0, "with --map or --resume: no new landmarks - localise on the map (the rest counted unmapped)"}

#define KEEP_RUN_OPTS                                                                                               \
    {"spread", 1, "a global start: the particles spread over the start +- S m (x, y; 6-DoF: z too)"},             \
    {"spread-heading", 1, "with --spread: the heading known within +- DEG of the start's (default 180: unknown)"}, \
    {"spread-off", 1, "with --spread: the region's centre 'DX,DY[,DZ]' m off the start (default 0,0,0)"},         \
    {"checkpoint-every", 1, "write the run's checkpoint (the filter and its place in the drive) every N-th scan"}, \
    {"checkpoint", 1, "the run's checkpoint file (with --checkpoint-every; docs/maps.md)"},                       \
    {"resume", 1, "go on from a run's checkpoint: the filter as it was and the drive after that scan"}

/* the options of spec that are given, read and checked (the files read: a map, a checkpoint):
 * 0; 2 for a usage error, 1 for a file refused (said on stderr as "lslam CMD: ..."; nothing kept) */
int keep_opts_parse(const char *cmd, const cli_vals_t *v, const cli_opt_t *spec, size_t n, keep_opts_t *o);
void keep_opts_free(keep_opts_t *o);

#endif
