/* Maps for people and tools (tools/mapfile.c): `lslam map show F [--json] [--plot]`: what a map
 * holds; `lslam map import TXT|LCMLOG OUT`: a map from text or an LCM log; `lslam map lcm`: a map
 * as an LCM map_t; a map's rows as map_t (what live publishes). Files: tools/keep.h. Host side. */
#ifndef LSLAM_TOOLS_MAPFILE_H
#define LSLAM_TOOLS_MAPFILE_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/filter.h"
#include "lslam/filter3.h"
#include "keep.h"

/* ---- a map as an LCM map_t (ports/lcm/types/map_t.lcm): what live publishes, what `map lcm`
 * writes; the map format's records field for field (an id LSLAM_ID_UNKNOWN as -1) ---------- */
#define MAP_MSG_ROWS (LSLAM_MAX_LANDMARKS > LSLAM3_MAX_LANDMARKS ? LSLAM_MAX_LANDMARKS : LSLAM3_MAX_LANDMARKS)
typedef struct {
    int64_t id[MAP_MSG_ROWS];
    float pos[MAP_MSG_ROWS][3], cov[MAP_MSG_ROWS][6];
    float *pos_rows[MAP_MSG_ROWS], *cov_rows[MAP_MSG_ROWS]; /* lcm-gen's rows: a pointer each */
    int8_t confirmed[MAP_MSG_ROWS];
    int32_t sightings[MAP_MSG_ROWS];
    int32_t n;
} map_rows_t;

/* the rows of a map (bytes lslam_map_check passed) */
void map_rows_of(const uint8_t *map, size_t len, map_rows_t *out);

/* the map_t of those rows at utime, encoded into buf (cap bytes): its length, or -1 */
int map_rows_encode(map_rows_t *rows, int64_t utime, void *buf, int cap);

/* lslam map show FILE [--json] | import TXT OUT [--sigma-m S]: the exit status */
int cmd_map(int argc, char **argv);

#endif
