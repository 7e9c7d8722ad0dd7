#!/usr/bin/env bash
# examples/seed_study/run.sh -- the seed study on the localising set-up (issue 18), end
# to end: its campaigns, then SEED_STUDY.md.
#
# The set-up: the slab of examples/localising_slab_seeds.json (4,500 P2 clumps, sigma3 on
# a membrane over the X3 faces, smooth platens) with rolling resistance mu_r = 0.3 while
# shearing (off while compacting), whose plane strain forms a detected band in 8 of 8
# packing seeds (benchmarks/RESULTS.md, session 19). What it runs, seed by seed (so that
# every factor of the study has its first seeds before any has its last), each campaign
# resumable and skipping complete runs:
#   plane_strain/    examples/seed_study/plane_strain_rolling_03.json     plane strain, seeds 1-8
#   b_sweep/         examples/seed_study/b_sweep_rolling_03.json          b = 0, 0.25, 0.5, 0.75, 1
#   shapes/          examples/seed_study/shapes_rolling_03.json           P1 / P2 / P3 at e0 0.78, b = 0.5
#   confinement/     examples/seed_study/confinement_rolling_03.json      sigma3 100 / 500 / 1000 kPa, Hertz-Mindlin
#   constant_volume/ examples/seed_study/constant_volume_rolling_03.json  seed 001's constant-volume plane strain
# and after every seed `granlab study OUT examples/seed_study/records -o OUT/study`, which
# writes OUT/study/SEED_STUDY.md (the papers' conclusions against granlab, point by
# point), study.json, figures/ (CSV and PNG) and each campaign's report.html, from the
# runs here and the records of runs made before (on other machines too; a run here wins
# its name); the records of every run read then go back to examples/seed_study/records/,
# so that the study outlives the run folders (commit them). The same campaigns without
# rolling resistance (examples/seed_study/b_sweep.json, ...; the study of sessions 14-19)
# keep their records in examples/seed_study/candidates/no_rolling/.
# Cost: 7-10 min per run on one core of a 2-core machine alone (longer beside another),
# 13 runs per seed (the b sweep's five share one preparation): about 15-20 run-hours for
# eight seeds.
# Stopped (Ctrl-C, SIGTERM), it keeps its checkpoints; run it again to continue.
#
# How: bash examples/seed_study/run.sh [BUILD_DIR] [OUT_DIR]     (default build, runs/seed_study)
#      SEEDS="1 2" bash examples/seed_study/run.sh                 (only these packing seeds)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
out=${2:-runs/seed_study}
seeds=${SEEDS:-1 2 3 4 5 6 7 8}
records=examples/seed_study/records
mkdir -p "$out"
for s in $seeds; do
  "$build/granlab" run examples/seed_study/plane_strain_rolling_03.json -o "$out/plane_strain" --only "seed=$s"
  "$build/granlab" run examples/seed_study/b_sweep_rolling_03.json -o "$out/b_sweep" --only "seed=${s}_*"
  "$build/granlab" run examples/seed_study/shapes_rolling_03.json -o "$out/shapes" --only "*_seed=$s"
  "$build/granlab" run examples/seed_study/confinement_rolling_03.json -o "$out/confinement" --only "seed=${s}_*"
  "$build/granlab" run examples/seed_study/constant_volume_rolling_03.json -o "$out/constant_volume" --only "seed=$s"
  inputs=("$out")
  compgen -G "$records/*/*.json" > /dev/null && inputs+=("$records")
  "$build/granlab" study "${inputs[@]}" -o "$out/study"
  mkdir -p "$records"
  cp -R "$out/study/records/." "$records/"
done
echo "seed study: $out/study/SEED_STUDY.md"
