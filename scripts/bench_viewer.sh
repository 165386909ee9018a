#!/usr/bin/env bash
# `make bench`, the viewer's part: UI frame times at a 1280x720 render while the workers render
# with fourier and the focus changes every 0.2 s (each change restarts the analysis and the
# passes). Prints the slowest and median frame against the 50 ms budget.
set -euo pipefail
build=${1:-build}
cd "$(dirname "$0")/.."
[ -x "$build/fdof-view" ] || { echo "bench_viewer: no $build/fdof-view"; exit 0; }
command -v xvfb-run > /dev/null || { echo "bench_viewer: xvfb-run missing"; exit 0; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
{
  echo "wait seconds 2"
  for i in $(seq 1 20); do
    awk -v i="$i" 'BEGIN { printf "set focus %.3f\nwait seconds 0.2\n", 1.0 + 0.15 * i }'
  done
  echo "wait seconds 2"
  echo "quit"
} > "$work/script.txt"
xvfb-run -a -s '-screen 0 1920x1080x24' "$build/fdof-view" assets/scenes/kitchen/kitchen.gltf --width 1280 --height 720 \
  --script "$work/script.txt" --frame-log "$work/frames.txt" > "$work/log.txt" 2>&1 || { cat "$work/log.txt"; exit 1; }
sort -g "$work/frames.txt" | awk '{ f[NR] = $1 } END {
  p99 = int(0.99 * NR) + 1; if (p99 > NR) p99 = NR
  printf "viewer, kitchen at 1280x720, 20 focus changes while rendering: %d frames, median %.1f ms, 99th percentile %.1f ms, slowest %.1f ms (budget 50 ms)\n", NR, 1000 * f[int(NR / 2) + 1], 1000 * f[p99], 1000 * f[NR] }'
