#!/bin/sh
# Draws DIR/error_vs_time.png and DIR/error_vs_rays.png from DIR/errors.csv with gnuplot
# (Debian package gnuplot-nox), one curve per method in the order the CSV lists them.
# Usage: scripts/plot_errors.sh DIR
set -eu
dir=${1:?usage: plot_errors.sh DIR}
csv="$dir/errors.csv"
[ -f "$csv" ] || { echo "plot_errors.sh: no $csv" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "plot_errors.sh: gnuplot is not installed (scripts/install-deps.sh)" >&2; exit 1; }
case "$dir" in *\'*|*\"*) echo "plot_errors.sh: quotes in the path are not supported" >&2; exit 1;; esac
methods=$(awk -F, 'NR > 1 && !seen[$1]++ { printf "%s%s", (n++ ? " " : ""), $1 }' "$csv")
exec gnuplot -e "csv='$csv'; outdir='$dir'; methods='$methods'" "$(dirname "$0")/plot_errors.gp"
