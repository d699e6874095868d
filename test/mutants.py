#!/usr/bin/env python3
"""Mutation audit of the core, the port layer and the tools' readers: `make mutants`.

Each mutation of test/mutants.txt is a realistic bug: one exact edit of one file of the core, the ports or the tools. It
is applied alone to a scratch copy of the tree, the test binary it names is rebuilt there, and the
mutation is killed when the named test fails (or the binary crashes or hangs before it passes).
Only targeted unit tests are named: golden comparisons (test/e2e.sh) take no part in the verdict,
because `make golden` blesses any change meant to move the numbers.

Before any mutation, every named test must pass on the unmutated copy, and every edit must apply
exactly once. A mutation marked `survives:` is an explained survivor (an equivalent mutation);
it counts as not killed. Exit status: 0 when every unmarked mutation is killed and every marked
one survives; 1 otherwise (or on a malformed list, an edit that does not apply or compile).

Usage: test/mutants.py [--list FILE] [--only ID[,ID..]] [--keep] [--jobs N] [--workers W]
Prints one line per mutation (in the list's order) and ends with `mutants: killed K of N`.
W scratch trees judge W mutations at once (default 2: one rebuild of a file and one test binary
each are single-threaded, so two cores take half the time).
"""
import argparse
import os
import queue
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# the scratch trees' core: a mutation recompiles its file (and a header's includers) about five
# times faster than at -O3, and whether a test sees a bug does not depend on the level (the
# unmutated copy passes every named test first, at this level)
CORE_OPT = "-Og"


class Mutant:
    def __init__(self, mid, title, line):
        self.id = mid
        self.title = title
        self.line = line
        self.file = None
        self.binary = None
        self.test = None
        self.survives = None
        self.old = []
        self.new = []


def parse(path):
    """Blocks: `== ID title`, then `file:`, `kill: BINARY TEST`, optional `survives: why`,
    the removed lines with `-` and the added lines with `+` (a bare `+` adds nothing)."""
    out = []
    cur = None
    with open(path, encoding="utf-8") as fh:
        for no, raw in enumerate(fh, 1):
            line = raw.rstrip("\n")
            if line.startswith("#") or (not line.strip() and cur is None):
                continue
            m = re.match(r"^== (\S+) (.+)$", line)
            if m:
                cur = Mutant(m.group(1), m.group(2), no)
                out.append(cur)
                continue
            if cur is None:
                raise SystemExit(f"{path}:{no}: text before the first '== ID title'")
            if not line.strip():
                continue
            if line.startswith("file: "):
                cur.file = line[6:].strip()
            elif line.startswith("kill: "):
                parts = line[6:].split()
                if len(parts) != 2:
                    raise SystemExit(f"{path}:{no}: 'kill: BINARY TEST' expected")
                cur.binary, cur.test = parts
            elif line.startswith("survives: "):
                cur.survives = line[10:].strip()
            elif line.startswith("-"):
                cur.old.append(line[1:])
            elif line.startswith("+"):
                if line != "+":
                    cur.new.append(line[1:])
            else:
                raise SystemExit(f"{path}:{no}: unexpected line: {line}")
    ids = set()
    for m in out:
        if not (m.file and m.binary and m.test and m.old):
            raise SystemExit(f"{path}:{m.line}: mutation {m.id} needs file:, kill: and '-' lines")
        if not m.file.startswith(("src/", "ports/", "tools/")):
            raise SystemExit(f"{path}:{m.line}: mutation {m.id}: only the core (src/), the port "
                             "layer (ports/) and the tools' readers (tools/) are mutated")
        if m.id in ids:
            raise SystemExit(f"{path}:{m.line}: mutation id {m.id} repeated")
        ids.add(m.id)
    return out


def mutated_text(m, text):
    old = "\n".join(m.old) + "\n"
    new = "\n".join(m.new) + ("\n" if m.new else "")
    count = text.count(old)
    if count != 1:
        raise SystemExit(f"mutation {m.id} ({m.file}): its '-' lines occur {count} times, not once")
    return text.replace(old, new)


def tracked_files():
    try:
        res = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                             capture_output=True, text=True)
        return [f for f in res.stdout.splitlines() if os.path.isfile(os.path.join(ROOT, f))]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for top in ("Makefile", "src", "include", "test", "tools", "ports", "data", "scripts", "lslam.pc.in"):
            p = os.path.join(ROOT, top)
            if os.path.isfile(p):
                files.append(top)
            for d, _, names in os.walk(p):
                files += [os.path.relpath(os.path.join(d, n), ROOT) for n in names]
        return files


def make(tree, targets, jobs, log):
    res = subprocess.run(["make", "-s", f"-j{jobs}", "BUILD=build", f"CORE_OPT={CORE_OPT}"] + targets, cwd=tree,
                         stdout=log, stderr=subprocess.STDOUT)
    return res.returncode == 0


def run_test(tree, binary, timeout):
    """{test name: passed} from the binary's TAP output; None for a crash or a hang"""
    env = dict(os.environ, CMOCKA_MESSAGE_OUTPUT="TAP")
    try:
        res = subprocess.run([os.path.join(tree, "build", "test", binary)], cwd=tree, env=env,
                             capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "timeout"
    results = {}
    for line in res.stdout.splitlines():
        m = re.match(r"^(not ok|ok) \d+ - (\S+)", line)
        if m:
            results[m.group(2)] = m.group(1) == "ok"
    return results, res.returncode


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--list", default=os.path.join(ROOT, "test", "mutants.txt"))
    ap.add_argument("--only", default="")
    ap.add_argument("--keep", action="store_true", help="keep the scratch tree")
    ap.add_argument("--jobs", type=int, default=2, help="make -j of the first build")
    ap.add_argument("--workers", type=int, default=2, help="mutations judged at once")
    ap.add_argument("--scratch", default=os.path.join(ROOT, "build", "mutants"))
    ap.add_argument("--check", action="store_true",
                    help="only check that every edit applies exactly once (make test runs this)")
    args = ap.parse_args()
    mutants = parse(args.list)
    if args.only:
        want = set(args.only.split(","))
        mutants = [m for m in mutants if m.id in want]
        if len(mutants) != len(want):
            raise SystemExit("mutants: --only names an unknown id")
    # every edit applies to the tree as it is
    originals = {}
    for m in mutants:
        if m.file not in originals:
            with open(os.path.join(ROOT, m.file), encoding="utf-8") as fh:
                originals[m.file] = fh.read()
        mutated_text(m, originals[m.file])
    if args.check:
        print(f"ok 1 - every one of the {len(mutants)} mutations of test/mutants.txt applies exactly once")
        return
    workers = max(1, args.workers)
    tree = os.path.join(args.scratch, "tree")
    for t in [tree] + [f"{tree}{w}" for w in range(1, workers)]:
        if os.path.isdir(t):
            shutil.rmtree(t)
    for f in tracked_files():
        if f.startswith("build/"):
            continue
        dst = os.path.join(tree, f)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copy2(os.path.join(ROOT, f), dst)
    binaries = sorted({m.binary for m in mutants})
    targets = [f"build/test/{b}" for b in binaries]
    logpath = os.path.join(args.scratch, "build.log")
    t0 = time.time()
    with open(logpath, "w") as log:
        if not make(tree, targets, args.jobs, log):
            raise SystemExit(f"mutants: the unmutated copy does not build (see {logpath})")
    # the named tests pass without a mutation
    for b in binaries:
        res, rc = run_test(tree, b, 300)
        for m in mutants:
            if m.binary == b and (res is None or res.get(m.test) is not True):
                raise SystemExit(f"mutants: {b} {m.test} does not pass on the unmutated copy "
                                 f"(rc {rc}): fix the test or the name in {args.list}")
    # the other workers' trees: copies of the built one (timestamps kept, so nothing rebuilds)
    trees = queue.Queue()
    trees.put(tree)
    for w in range(1, workers):
        shutil.copytree(tree, f"{tree}{w}", symlinks=True)
        trees.put(f"{tree}{w}")
    per_jobs = 1 if workers > 1 else args.jobs

    def judge(m):
        """(verdict, other, dead, listed wrongly) of mutation m, in a free scratch tree"""
        t = trees.get()
        try:
            path = os.path.join(t, m.file)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(mutated_text(m, originals[m.file]))
            with open(os.path.join(t, "mutant.log"), "a") as log:
                log.write(f"\n==== {m.id}\n")
                log.flush()
                built = make(t, [f"build/test/{m.binary}"], per_jobs, log)
            dead = False
            if not built:
                verdict, other, wrong = "does not compile", "", True
            else:
                res, rc = run_test(t, m.binary, 300)
                if res is None or m.test not in res:
                    dead = True
                    other = f"(the binary stopped: {rc})"
                else:
                    dead = not res[m.test]
                    fails = sorted(n for n, ok in res.items() if not ok and n != m.test)
                    other = ("also: " + " ".join(fails)) if fails else ""
                verdict = "killed" if dead else "SURVIVED"
                wrong = dead == (m.survives is not None)
                if wrong and m.survives is not None:
                    verdict = "killed, but listed as a survivor"
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(originals[m.file])
            return verdict, other, dead, wrong
        finally:
            trees.put(t)

    killed = 0
    bad = []
    with ThreadPoolExecutor(max_workers=workers) as ex:
        for m, (verdict, other, dead, wrong) in zip(mutants, ex.map(judge, mutants)):
            killed += 1 if dead else 0
            if wrong:
                bad.append(m)
            note = f"  [survivor: {m.survives}]" if m.survives and verdict == "SURVIVED" else ""
            print(f"{m.id:5s} {verdict:16s} {m.binary}:{m.test}  {m.title} {other}{note}", flush=True)
    print(f"mutants: killed {killed} of {len(mutants)} ({time.time() - t0:.0f} s)")
    if not args.keep:
        for w in range(workers):
            shutil.rmtree(tree if w == 0 else f"{tree}{w}", ignore_errors=True)
    if bad:
        print("mutants: not as listed: " + " ".join(m.id for m in bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
