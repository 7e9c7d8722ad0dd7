#!/usr/bin/env bash
# examples/plot_campaign.sh -- the curves people read, for every run of a campaign folder.
#
# What it draws (gnuplot, one PNG each, all runs overlaid, shearing rows of macro.csv):
#   DIR/plots/sin_phi.png   sin(phi_mob) against axial strain eps1
#   DIR/plots/eps_v.png     volumetric strain eps_v = (V - V0)/V0 (dilation positive)
#   DIR/plots/b.png         measured b = (s2 - s3)/(s1 - s3)
#   DIR/plots/Zm.png        mechanical coordination number
#   DIR/plots/Iuf.png       unbalanced force index
# How: bash examples/plot_campaign.sh DIR   (DIR as given to granlab run -o)
set -euo pipefail
dir=${1:?usage: plot_campaign.sh CAMPAIGN_DIR}
mkdir -p "$dir/plots"
runs=()
for r in "$dir"/*/; do
  r=${r%/}
  [ -f "$r/macro.csv" ] && [ -f "$r/summary.json" ] && runs+=("$r")
done
[ "${#runs[@]}" -gt 0 ] || { echo "no complete runs in $dir" >&2; exit 1; }
for r in "${runs[@]}"; do
  # shearing rows only: column 3 is the stage label
  awk -F, 'NR == 1 || $3 ~ /^shear/' "$r/macro.csv" > "$r/.shear.csv"
done
plot() {  # column title file
  local col=$1 title=$2 file=$3 cmd="" sep=""
  for r in "${runs[@]}"; do
    cmd+="$sep'$r/.shear.csv' every ::1 using 4:$col with lines lw 2 title '$(basename "$r")'"
    sep=", "
  done
  gnuplot <<GP
set datafile separator ','
set terminal pngcairo size 900,600 noenhanced
set output '$dir/plots/$file'
set key outside right
set grid
set xlabel 'axial strain eps1'
set ylabel '$title'
plot $cmd
GP
}
plot 12 'sin(phi_mob) = (s1 - s3)/(s1 + s3)' sin_phi.png
plot 7 'eps_v = (V - V0)/V0, dilation positive' eps_v.png
plot 11 'b = (s2 - s3)/(s1 - s3)' b.png
plot 14 'Zm (Thornton 2000)' Zm.png
plot 15 'Iuf (Ng 2006)' Iuf.png
for r in "${runs[@]}"; do rm -f "$r/.shear.csv"; done
echo "plots of ${#runs[@]} run(s) in $dir/plots/"
