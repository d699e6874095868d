/* The maps' metrics of the evaluation (tools/ospa.c): the OSPA distance between point sets, and
 * the association against the truth. */
#ifndef LSLAM_TOOLS_OSPA_H
#define LSLAM_TOOLS_OSPA_H

#include <stddef.h>
#include <stdint.h>

/* OSPA distance (Schuhmacher, Vo & Vo 2008) between the true landmarks and a map: the optimal
 * assignment (Hungarian) of the smaller set into the larger with the distance cut at c, plus c for
 * every landmark the other set lacks, averaged over the larger set's size, in the p-norm:
 * ((min sum min(d, c)^p + c^p |m - n|) / max(m, n))^(1/p). It counts a wrong position, a missing
 * landmark and a false one together (0: the same map; c: nothing in common). O(max(m, n)^3).
 * NaN when both sets are empty or an allocation fails. */
double eval_ospa(const double (*a)[2], size_t m, const double (*b)[2], size_t n, double c, double p);
/* the same for points of dim coordinates each (a: m x dim, b: n x dim, row-major): the 6-DoF maps */
double eval_ospa_d(const double *a, size_t m, const double *b, size_t n, int dim, double c, double p);

/* The association against the truth (the planar and the 6-DoF runs alike; docs/simulator.md):
 * pairs (the filter's landmark id, the true landmark's id) of the heaviest particle's record of
 * every observation at every scan (filter id LSLAM_ID_UNKNOWN where it used none, true id
 * LSLAM_ID_UNKNOWN for a false detection), and `every` the same of every particle's record (NULL:
 * pairs'). A filter landmark stands for the true landmark most of every particle's observations
 * of it were (a false detection counting as one kind; ties to the lower id): the filter's ids are
 * issued once and kept by copies, so a landmark's observations are its own whichever particle is
 * heaviest at a scan. An observation of a true landmark is right when it went to a landmark that
 * stands for it; a false detection is used when it went to any. The map (ids of the heaviest
 * particle's landmarks at the end): the landmarks beyond the first standing for one true landmark
 * are copies, those standing for false detections false, those no record names unjudged (a loaded
 * map's). n == 0: every share NaN. 0, or -1 (out of memory: every share NaN). */
typedef struct {
    double right;        /* observations of true landmarks on a landmark standing for them */
    double clutter_used; /* false detections used (NaN: none) */
    size_t copies, false_lm, unjudged; /* the map's */
} eval_assoc_t;
int eval_association(const uint32_t (*pairs)[2], size_t n, const uint32_t (*every)[2], size_t n_every,
                     const uint32_t *map_ids, size_t n_map, eval_assoc_t *out);

#endif
