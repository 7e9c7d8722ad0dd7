#!/usr/bin/env bash
# benchmarks/bit_check.sh -- do two granlab binaries give the same bits? (performance issue:
# a faster step keeps every result unless the change is named and measured)
#
# Runs the three small campaigns of benchmarks/bit_check/ (250 four-sphere clumps; 250
# spheres; 250 clumps with rolling resistance and a sigma3 membrane: each compacted,
# consolidated at 100 kPa and sheared to 2 %) with binary A on 2 threads and binary B on 1
# and on 2, and compares each run's macro.csv byte for byte and its summary.json less the
# timings (wall_seconds, phase_seconds) and the version (a field only B writes is listed,
# not a difference). Exit 0 when all agree, 1 when any differs (the first differing line
# or fields are printed).
# Cost: about a minute on 2 cores.
#
# How: bash benchmarks/bit_check.sh OLD_GRANLAB NEW_GRANLAB [SCRATCH_DIR]
#      (e.g. a copy of build/granlab taken before the change, and build/granlab;
#      SCRATCH_DIR new or empty, by default a fresh temporary folder)
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: bash benchmarks/bit_check.sh OLD_GRANLAB NEW_GRANLAB [SCRATCH_DIR]" >&2
  exit 2
fi
old=$1
new=$2
here=$(cd "$(dirname "$0")" && pwd)
scratch=${3:-$(mktemp -d -t granlab_bit_check.XXXXXX)}
# a folder with earlier runs would have them skipped as complete: the comparison would be stale
if [ -e "$scratch" ] && [ -n "$(ls -A "$scratch")" ]; then
  echo "bit_check: $scratch is not empty; name a new or empty folder" >&2
  exit 2
fi
mkdir -p "$scratch"

# summary.json B against A: every field A writes must be equal, less those that are not
# results; a field only B writes (a new measure) is listed, not a difference
compare_summaries() {
  python3 -c 'import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
for d in (a, b):
    for k in ("wall_seconds", "phase_seconds", "version"):
        d.pop(k, None)
differ = [k for k in a if a[k] != b.get(k, "(absent)")]
for k in differ[:4]:
    print("  %s: %s against %s" % (k, a[k], b.get(k, "(absent)")))
added = sorted(set(b) - set(a))
if added and not differ:
    print("  fields only the new one writes: " + ", ".join(added))
sys.exit(1 if differ else 0)' "$1" "$2"
}

status=0
for cfg in "$here"/bit_check/*.json; do
  name=$(basename "$cfg" .json)
  "$old" run "$cfg" -o "$scratch/old_t2/$name" -t 2 -q
  for t in 1 2; do
    "$new" run "$cfg" -o "$scratch/new_t$t/$name" -t "$t" -q
    a="$scratch/old_t2/$name/run"
    b="$scratch/new_t$t/$name/run"
    if ! cmp -s "$a/macro.csv" "$b/macro.csv"; then
      echo "$name: macro.csv differs (old on 2 threads, new on $t):"
      diff "$a/macro.csv" "$b/macro.csv" | sed -n 2p | cut -c1-200
      status=1
    elif ! notes=$(compare_summaries "$a/summary.json" "$b/summary.json"); then
      echo "$name: summary.json differs (old on 2 threads, new on $t):"
      echo "$notes"
      status=1
    else
      echo "$name: the same bits (old on 2 threads, new on $t; $(wc -l < "$b/macro.csv") records)"
      if [ -n "$notes" ]; then echo "$notes"; fi
    fi
  done
done
echo "runs in $scratch"
exit $status
