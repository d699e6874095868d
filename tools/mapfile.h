/* Maps on disk (tools/mapfile.c): a map file read and checked, the best particle's map written
 * (the core's format, include/lslam/mapio.h; docs/maps.md), `lslam map show F [--json]`: what
 * a map holds, for people and for tools, and `lslam map import TXT OUT`: a map from text. Host side. */
#ifndef LSLAM_TOOLS_MAPFILE_H
#define LSLAM_TOOLS_MAPFILE_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/filter.h"
#include "lslam/filter3.h"

/* the whole file at path into *buf (malloc'd, *len bytes): 0, or -1 with err */
int file_read_all(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen);

/* the whole file at path into *buf (malloc'd, *len bytes), checked as a map: 0, or -1 with err
 * naming the file and the cause (unreadable, or the map's refusal) */
int map_file_read(const char *path, uint8_t **buf, size_t *len, char *err, size_t errlen);

/* particle's map of f (planar / 6-DoF) written to path (through path.tmp: a reader never sees half
 * a map): 0, or -1 with err */
int map_file_write(const lslam_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen);
int map_file_write3(const lslam3_filter_t *f, uint16_t particle, const char *path, char *err, size_t errlen);

/* lslam map show FILE [--json] | import TXT OUT [--sigma-m S]: the exit status */
int cmd_map(int argc, char **argv);

#endif
