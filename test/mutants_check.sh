#!/bin/sh
# The mutation audit's list (test/mutants.txt, run whole by `make mutants`) still applies to the
# tree: every mutation's removed lines occur exactly once in its file. Cheap, so make test checks
# it and a code change that moves a mutated line is caught before CI's mutation run.
out=$(python3 test/mutants.py --check 2>&1) && echo "$out" || echo "not ok 1 - $out"
