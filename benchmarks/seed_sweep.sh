#!/usr/bin/env bash
# benchmarks/seed_sweep.sh -- case d of the performance issue: the whole seed b-sweep
# campaign (examples/seed_b_sweep.json: 2,300 four-sphere clumps, preparation included,
# b = 0, 0.25, 0.5, 0.75, 1 to 20 % axial strain at I = 1e-3 and kappa = 1e5) as wall
# time, with the runs' own phase timers. Two runs at a time on 2 cores (granlab run's
# default), the last one on both cores.
#
# How: bash benchmarks/seed_sweep.sh [BUILD_DIR] [OUT_DIR]   (about 40 minutes; OUT_DIR new
#      or empty, by default a fresh temporary folder)
set -euo pipefail
build=${1:-build}
out=${2:-$(mktemp -d -t granlab_seed_sweep.XXXXXX)}
# the runs are timed from their start: a folder with earlier runs would have them skipped as
# complete, and the script deletes nothing it did not make
if [ -e "$out" ] && [ -n "$(ls -A "$out")" ]; then
  echo "seed_sweep: $out is not empty; name a new or empty folder" >&2
  exit 2
fi
start=$(date +%s.%N)
"$build/granlab" run examples/seed_b_sweep.json -o "$out" -q --timers
end=$(date +%s.%N)
for s in "$out"/*/summary.json; do
  python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print('run=%s steps=%d wall_seconds=%.0f phi_max_deg=%.2f e0=%.3f' % (sys.argv[1].split('/')[-2], j['steps'], j['wall_seconds'], j['phi_max_deg'], j['e0']))" "$s"
done
awk -v a="$start" -v b="$end" 'BEGIN { printf "case=d_seed_b_sweep runs=5 threads=2 seconds=%.0f minutes=%.1f\n", b - a, (b - a) / 60 }'
echo "runs in $out"
