/* The 6-DoF filter's parameters as text (tools/params3.c): every field of lslam3_params_t by
 * name, one setter for a name and a value, the drive's settings as lslam_msg.drive_t carries them
 * ("dof 6", then "NAME VALUE" lines, the start pose last) and their reader. Used by convert and
 * replay (the drive_t of a 6-DoF LCM log) and by the live process's configuration file (dof = 6).
 * Host side. */
#ifndef LSLAM_TOOLS_PARAMS3_H
#define LSLAM_TOOLS_PARAMS3_H

#include <stddef.h>

#include "lslam/filter3.h"

/* set the field `name` of prm from the text `val` (a number; kind: a filter's name; motion: rigid,
 * airplane or its number): 0, 1 when no field has that name, -1 for a value the field cannot take
 * (not a number, not finite, beyond its type) - the filter's own check judges the rest */
int params3_set(lslam3_params_t *prm, const char *name, const char *val);

/* the drive's settings: "dof 6\n", every field, "start_p X Y Z", "start_R R00 .. R22"; the
 * length (the text cut at cap - 1 when longer) */
size_t params3_text(const lslam3_params_t *prm, const float p0[3], const float R0[9], char *buf, size_t cap);

/* the settings back: every field and the start, each exactly once; 0, or -1 with err naming the
 * line (label: where the text came from) */
int params3_parse(const char *label, const char *text, lslam3_params_t *prm, float p0[3], float R0[9], char *err,
                  size_t errlen);

#endif
