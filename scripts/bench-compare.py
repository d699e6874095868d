#!/usr/bin/env python3
"""Paired per-run comparison of two `lslam bench --json` results of the same drives (the same
scenario, runs and seeds, e.g. one build against another): for every filter and particle count
in both, the geometric mean of the per-run position-error ratios B / A with its 95 % interval
(a t interval on the log ratios), the runs where B is better, and the median time per step of
each. Exit status 1 when the two files are not the same drives.

    python3 scripts/bench-compare.py A.json B.json
"""
import json
import math
import sys

# two-sided 95 % t quantiles by degrees of freedom (1..30), the normal's beyond
T95 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
       2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
       2.052, 2.048, 2.045, 2.042]


def cells(doc):
    return {(c["filter"], c["particles"]): c for c in doc.get("results", doc.get("cells", []))}


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    a, b = (json.load(open(p)) for p in argv[1:])
    for key in ("scenario", "runs", "seed"):
        if a.get(key) != b.get(key):
            print("bench-compare: %s differs (%r, %r): not the same drives" % (key, a.get(key), b.get(key)),
                  file=sys.stderr)
            return 1
    ca, cb = cells(a), cells(b)
    print("%s, %d runs from seed %d: B / A (%s / %s)" % (a["scenario"], a["runs"], a["seed"], argv[2], argv[1]))
    print("%-12s %4s  %-26s %-9s %12s %12s" % ("filter", "N", "error ratio [95 %]", "B better", "A ms/step",
                                                 "B ms/step"))
    for key in sorted(set(ca) & set(cb), key=lambda k: (k[0], k[1])):
        ea = ca[key]["position_error_m"]["per_run"]
        eb = cb[key]["position_error_m"]["per_run"]
        logs = [math.log(y / x) for x, y in zip(ea, eb)
                if x is not None and y is not None and x > 0 and y > 0]
        n = len(logs)
        if n == 0:
            continue
        m = sum(logs) / n
        if n > 1:
            sd = math.sqrt(sum((v - m) ** 2 for v in logs) / (n - 1))
            half = (T95[n - 2] if n - 1 <= len(T95) else 1.96) * sd / math.sqrt(n)
        else:
            half = float("inf")
        better = sum(1 for v in logs if v < 0)
        ta = ca[key]["time_per_step_ms"]["median"]
        tb = cb[key]["time_per_step_ms"]["median"]
        print("%-12s %4d  %.3f [%.3f, %.3f]%6s %3d/%-5d %12.4f %12.4f" % (
            key[0], key[1], math.exp(m), math.exp(m - half), math.exp(m + half), "", better, n, ta, tb))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
