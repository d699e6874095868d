/**
 * @file checkpoint.h
 * @brief A checkpoint of the whole filter, planar or 6-DoF: every particle in use, the weights,
 *        the maps, the random generator, the held control, the counters - restored, the run goes
 *        on bit for bit as if it had never stopped (a firmware reset, a replay resumed). Written
 *        by the core into a caller-owned buffer and restored from one: no allocation, no I/O.
 *
 * Unlike a map (mapio.h: little-endian fields, portable), a checkpoint is the state's own bytes
 * and is for the build that wrote it: its header (32 bytes, little-endian) carries "LSCK", the
 * format, the dimension, the writer's LSLAM_BUILD_KEY (capacities and layout version), the
 * state's size, the size of the part before the particles and of one particle, the particles
 * written, and a CRC-32 of the header (this field 0) and the payload. The payload: the state up
 * to its particles, the kind's function pointer zeroed (set again from the kind at restore), then
 * the particles in use. Bytes: lslam_checkpoint_bytes(). docs/maps.md.
 */
#ifndef LSLAM_CHECKPOINT_H
#define LSLAM_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "lslam/filter.h"
#include "lslam/filter3.h"
#include "lslam/runner.h"
#include "lslam/runner3.h"
#include "lslam/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSLAM_CKPT_FORMAT 1u
#define LSLAM_CKPT_HEADER_BYTES 32u

/** Why a checkpoint was refused. */
typedef enum {
    LSLAM_CKPT_OK = 0,
    LSLAM_CKPT_TRUNCATED = 1, /**< shorter than its header or than the header says */
    LSLAM_CKPT_MAGIC = 2,     /**< not a checkpoint (no "LSCK") */
    LSLAM_CKPT_VERSION = 3,   /**< another format version */
    LSLAM_CKPT_KIND = 4,      /**< another dimension than the state asked to restore it, or another
                                   kind of state (a filter's checkpoint for a runner, or back) */
    LSLAM_CKPT_BUILD = 5,     /**< written by a build of other capacities, layout or state size */
    LSLAM_CKPT_SIZE = 6,      /**< the payload's size not the header's, or bytes after it */
    LSLAM_CKPT_CRC = 7,       /**< the CRC does not match: the bytes were changed */
    LSLAM_CKPT_STATE = 8      /**< the state is not one the filter can run (not initialised, its
                                   parameters refused, a particle count beyond the capacity) */
} lslam_ckpt_error_t;

/** Bytes of the checkpoint of an initialised filter (0 for NULL or an uninitialised one). O(1). */
size_t lslam_checkpoint_bytes(const lslam_filter_t *f);
size_t lslam3_checkpoint_bytes(const lslam3_filter_t *f);

/** Write the checkpoint of f into buf (cap bytes); *len the bytes written.
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL, an uninitialised filter); LSLAM_ERR_CAPACITY (cap below
 *  lslam_checkpoint_bytes(): buf untouched). O(state). */
lslam_status_t lslam_checkpoint_write(const lslam_filter_t *f, uint8_t *buf, size_t cap, size_t *len);
lslam_status_t lslam3_checkpoint_write(const lslam3_filter_t *f, uint8_t *buf, size_t cap, size_t *len);

/** Restore f from a checkpoint of len bytes: every rule of the header, the CRC, the state's
 *  parameters checked before a byte of f is written; refused, f is unchanged and *why (may be
 *  NULL) says why. The particles beyond the checkpoint's count are left as they were (unused).
 *  @return LSLAM_OK; LSLAM_ERR_ARG (NULL); LSLAM_ERR_BUILD (another build's: LSLAM_CKPT_BUILD);
 *  LSLAM_ERR_NUMERIC (refused otherwise: see *why). O(state). */
lslam_status_t lslam_checkpoint_restore(lslam_filter_t *f, const uint8_t *buf, size_t len, lslam_ckpt_error_t *why);
lslam_status_t lslam3_checkpoint_restore(lslam3_filter_t *f, const uint8_t *buf, size_t len, lslam_ckpt_error_t *why);

/** The runner's checkpoint (the onboard path's other state: its held samples, its clock, the
 *  record of what was fed, its counters), the same header with byte 7 = 1; with the filter's, the
 *  pair goes on bit for bit from where both were written. Bytes: constant for a build. O(1). */
size_t lslam_runner_checkpoint_bytes(void);
size_t lslam3_runner_checkpoint_bytes(void);

/** Write a runner's checkpoint. @return LSLAM_OK; LSLAM_ERR_ARG (NULL, a runner not attached);
 *  LSLAM_ERR_CAPACITY (cap too small). O(runner). */
lslam_status_t lslam_runner_checkpoint_write(const lslam_runner_t *r, uint8_t *buf, size_t cap, size_t *len);
lslam_status_t lslam3_runner_checkpoint_write(const lslam3_runner_t *r, uint8_t *buf, size_t cap, size_t *len);

/** Restore a runner from its checkpoint, attached to f (an initialised filter: restore the
 *  filter's checkpoint first). Refused (r unchanged, *why the cause): the header's rules, the CRC,
 *  a filter's checkpoint (LSLAM_CKPT_KIND), queues a runner cannot go on with or f not
 *  initialised (LSLAM_CKPT_STATE). @return as lslam_checkpoint_restore(). O(runner). */
lslam_status_t lslam_runner_checkpoint_restore(lslam_runner_t *r, lslam_filter_t *f, const uint8_t *buf, size_t len,
                                               lslam_ckpt_error_t *why);
lslam_status_t lslam3_runner_checkpoint_restore(lslam3_runner_t *r, lslam3_filter_t *f, const uint8_t *buf, size_t len,
                                                lslam_ckpt_error_t *why);

/** A short static description of a checkpoint error. */
const char *lslam_ckpt_error_str(lslam_ckpt_error_t e);

#ifdef __cplusplus
}
#endif

#endif /* LSLAM_CHECKPOINT_H */
