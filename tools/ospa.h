/* The OSPA distance between point sets (tools/ospa.c): the maps' metric of the evaluation. */
#ifndef LSLAM_TOOLS_OSPA_H
#define LSLAM_TOOLS_OSPA_H

#include <stddef.h>

/* OSPA distance (Schuhmacher, Vo & Vo 2008) between the true landmarks and a map: the optimal
 * assignment (Hungarian) of the smaller set into the larger with the distance cut at c, plus c for
 * every landmark the other set lacks, averaged over the larger set's size, in the p-norm:
 * ((min sum min(d, c)^p + c^p |m - n|) / max(m, n))^(1/p). It counts a wrong position, a missing
 * landmark and a false one together (0: the same map; c: nothing in common). O(max(m, n)^3).
 * NaN when both sets are empty or an allocation fails. */
double eval_ospa(const double (*a)[2], size_t m, const double (*b)[2], size_t n, double c, double p);
/* the same for points of dim coordinates each (a: m x dim, b: n x dim, row-major): the 6-DoF maps */
double eval_ospa_d(const double *a, size_t m, const double *b, size_t n, int dim, double c, double p);

#endif
