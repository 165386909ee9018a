#!/usr/bin/env bash
# `make run`: the viewer on the default scene, or, with no display, a headless render of it
# with its error-against-time report.
set -euo pipefail
build=${1:-build}
cd "$(dirname "$0")/.."
scene=assets/scenes/default/default.gltf
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ -x "$build/fdof-view" ]; then
  set +e
  "$build/fdof-view" "$scene"
  status=$?
  set -e
  [ $status -ne 3 ] && exit $status
fi
echo "fdof: no display available: rendering $scene headless instead."
mkdir -p out
"$build/fdof" render "$scene" --width 320 --height 240 --spp 1024 --seed 1 --quiet -o out/default-reference.exr
echo "fdof: reference: out/default-reference.exr (1024 spp, seed 1)"
"$build/fdof" render "$scene" --width 320 --height 240 --spp 64 --seed 0 --png \
  --reference out/default-reference.exr --report out/default-report.csv --stats out/default-stats.json -o out/default.exr
echo
echo "error against time (stratified; relMSE = mean of (x - y)^2 / (y^2 + 0.01)):"
column -s, -t out/default-report.csv 2>/dev/null || cat out/default-report.csv
echo
echo "wrote out/default.exr, out/default.png, out/default-report.csv, out/default-stats.json"
