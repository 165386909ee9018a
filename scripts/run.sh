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
# Every method within the same time budget against one cached stratified reference: the EXR
# of each, error against time as CSV and plots, and the summary (docs/compare.md).
"$build/fdof" compare "$scene" --width 320 --height 240 --time-budget 8 --reference-spp 1024 \
  --cache-dir out/cache -o out/default-compare
echo
cat out/default-compare/summary.md
echo
echo "wrote out/default-compare/: fourier.exr (and one EXR per method), errors.csv, error_vs_time.png,"
echo "error_vs_rays.png, crops and summary.md"
