#!/bin/sh
# The core's layering (docs/architecture.md): no core file includes anything from ports/ or
# tools/, and the call graph among the core's object files has no circle (a file calls only
# files below it). Reads the symbols of the objects the build made (nm). TAP-like output.
BUILD=${BUILD:-build}
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
notok() { n=$((n + 1)); echo "not ok $n - $1"; }

bad=$(grep -nE '#include +"(\.\./|tools/|ports/)|#include +"(common|log|run|sim|dataset|smooth|eval|cli|stats|svg)\.h"' src/*.c src/*.h include/lslam/*.h)
if [ -z "$bad" ]; then ok "no core file includes ports/ or tools/"; else notok "core includes outside the core: $bad"; fi

objs=$(ls "$BUILD"/core/*.o 2>/dev/null)
if [ -z "$objs" ]; then notok "no core objects in $BUILD/core (build first)"; exit 0; fi
# edges "a b": a's object uses a symbol b's object defines (a != b)
edges=$(for o in $objs; do
    f=$(basename "$o" .o)
    nm "$o" | awk -v f="$f" '$1 ~ /^[TDBR]$/ || $2 ~ /^[TDBR]$/ { print "def", f, $NF } $1 == "U" { print "use", f, $2 }'
done | awk '$1 == "def" { d[$3] = $2; next } { u[++n] = $2 " " $3 } END { for (i = 1; i <= n; i++) { split(u[i], a, " "); if ((a[2] in d) && d[a[2]] != a[1]) print a[1], d[a[2]] } }' | sort -u)
# a circle: depth-first search for a back edge
cycle=$(printf '%s\n' "$edges" | awk '
    NF == 2 { adj[$1] = adj[$1] " " $2; node[$1] = 1; node[$2] = 1 }
    function dfs(v,   k, w, m, i) {
        state[v] = 1; path[++depth] = v
        m = split(adj[v], w, " ")
        for (i = 1; i <= m; i++) {
            if (state[w[i]] == 1) { s = ""; for (k = 1; k <= depth; k++) s = s path[k] " -> "; found = s w[i]; return 1 }
            if (state[w[i]] == 0 && dfs(w[i])) return 1
        }
        state[v] = 2; depth--
        return 0
    }
    END { for (v in node) if (state[v] == 0 && dfs(v)) { print found; exit } }')
if [ -z "$cycle" ]; then
    ok "no circle among the core's files ($(printf '%s\n' "$edges" | grep -c .) call edges)"
else
    notok "a circle among the core's files: $cycle"
fi
# nothing below filter.c calls into it (the runner, the map's bytes and the checkpoint sit above
# it, on its accessors)
up=$(printf "%s\n" "$edges" | awk '$2 == "filter" && $1 != "runner" && $1 != "mapio" && $1 != "checkpoint" { print $1 }' | tr "\n" " ")
if [ -z "$up" ]; then ok "nothing below filter.c calls into it"; else notok "files calling into filter.c: $up"; fi
# an index wider than its counter fails the build (config.h)
if echo '#include "lslam/config.h"' | ${CC:-cc} -Iinclude -DLSLAM_MAX_OBS=1024 -DLSLAM_MAX_CANDIDATES=64 -fsyntax-only -x c - 2>/dev/null; then
    notok "LSLAM_MAX_OBS 1024 x LSLAM_MAX_CANDIDATES 64 compiles (the pair count would wrap)"
else
    ok "LSLAM_MAX_OBS x LSLAM_MAX_CANDIDATES beyond uint16_t is a build error"
fi
