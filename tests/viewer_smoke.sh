#!/usr/bin/env bash
# The viewer under Xvfb (Mesa llvmpipe), driven by a script: it opens the default scene, renders
# progressively, refocuses by a click, takes screenshots and exports an EXR with every layer.
set -euo pipefail
viewer=$1
source_dir=$2
screenshot_check=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/script.txt" <<SCRIPT
# The image on screen is the render's: at E 1 (the panel's largest) a few passes, and once the
# render is finished (wait passes returns then) the image stays for the screenshot and export.
set target-error 1
wait passes 20
wait seconds 0.3
screenshot $work/first.png
export $work/first.exr
set target-error 0.05
set focus 1.0
wait passes 3
screenshot $work/near.png
click 80 50
wait passes 3
view depth
screenshot $work/depth.png
view density
screenshot $work/density.png
view beauty
export $work/view.exr
wait seconds 1
reference $work/view.exr
view relerror
screenshot $work/relerror.png
open $source_dir/assets/scenes/cubes/cubes.gltf
wait passes 2
export $work/cubes.exr
view beauty
set target-error 0.4
# The whole schedule at 0.4 (1.6, 1.13, 0.8, 0.57, 0.4): the overlay check needs a finished image.
wait passes 5
wait seconds 0.5
screenshot $work/plain.png
set overlay 1
wait seconds 0.3
screenshot $work/overlay.png
set max-image-spp 0.5
set max-lens-spp 3
set refinement 0
wait passes 2
export $work/capped.exr
# A map of another method shows nothing, as a view never shown does (it showed the texture it had).
view density
wait seconds 0.3
screenshot $work/density_fourier.png
method stratified
wait passes 1
screenshot $work/density_stratified.png
view occlusion
wait seconds 0.3
screenshot $work/occlusion_stratified.png
quit
SCRIPT
xvfb-run -a -s '-screen 0 1280x720x24' sh -c "\"$viewer\" \"$source_dir/assets/scenes/default/default.gltf\" --width 160 --height 120 --script \"$work/script.txt\" --frame-log \"$work/frames.txt\" > \"$work/log.txt\" 2>&1; echo \$? > \"$work/rc\""
cat "$work/log.txt"
rc=$(cat "$work/rc")
[ "$rc" = 0 ] || { echo "viewer exited with $rc"; exit 1; }
for f in near.png depth.png density.png relerror.png plain.png overlay.png view.exr cubes.exr frames.txt; do [ -s "$work/$f" ] || { echo "missing $f"; exit 1; }; done
header=$(exrheader "$work/view.exr")
# The viewer renders with fourier by default: the maps and samples.Y are exported too.
for layer in R G B A Z N.X albedo.R coc.Y bandwidth.Y density.Y lens_spp.Y occlusion.Y samples.Y; do
  # A here-string, not a pipe: under pipefail, grep -q quitting at its first match could kill
  # echo with SIGPIPE and fail the test (it did, once, in a loaded fresh clone).
  grep -q "^ *$layer," <<<"$header" || { echo "exported EXR lacks layer $layer"; exit 1; }
done
grep -q "focusDistance" <<<"$header" || { echo "exported EXR lacks focusDistance"; exit 1; }
# The click refocused: the exported focus is no longer the scripted 1.0 m.
focus=$(echo "$header" | sed -n 's/^focusDistance (type float): //p')
awk -v f="$focus" 'BEGIN { exit !(f > 1.05 || f < 0.95) }' || { echo "click did not refocus (focus $focus)"; exit 1; }
# The near and depth screenshots differ (the view switch took effect).
cmp -s "$work/near.png" "$work/depth.png" && { echo "depth view identical to beauty"; exit 1; }
cmp -s "$work/depth.png" "$work/density.png" && { echo "density view identical to depth"; exit 1; }
"$screenshot_check" beauty "$work/first.png" "$work/first.exr"
# The sample overlay draws the finished render's samples as dots in the false-colour map.
"$screenshot_check" overlay "$work/plain.png" "$work/overlay.png" 1000
# Switched to stratified, the density view drops the fourier map it showed: its image area is
# that of a view never shown with stratified.
"$screenshot_check" image-area-differs "$work/density_fourier.png" "$work/occlusion_stratified.png" > /dev/null ||
  { echo "the density view showed no map with fourier"; exit 1; }
if "$screenshot_check" image-area-differs "$work/density_stratified.png" "$work/occlusion_stratified.png"; then
  echo "with stratified, the density view still shows the fourier map it had"; exit 1
fi
# N_s and N_l set in the viewer clamp the exported maps.
read -r _ density_max _ < <("$screenshot_check" layer-range "$work/capped.exr" density.Y)
read -r _ lens_max _ < <("$screenshot_check" layer-range "$work/capped.exr" lens_spp.Y)
awk -v d="$density_max" -v l="$lens_max" 'BEGIN { exit !(d <= 0.5 * 1.0001 && d > 0.1 && l <= 3 && l >= 2) }' ||
  { echo "N_s = 0.5, N_l = 3 did not clamp the maps: density up to $density_max, lens samples up to $lens_max"; exit 1; }
# `open` loaded another scene: its export names it.
cubes_header=$(exrheader "$work/cubes.exr")
grep -q 'scene (type string): ".*cubes.gltf"' <<<"$cubes_header" || { echo "open did not load cubes.gltf"; exit 1; }
# `set refinement 0` reaches the render and its header; the default is on.
grep -q 'refinement (type int): 1' <<<"$cubes_header" || { echo "the viewer's export does not say the refinement was on"; exit 1; }
grep -q 'refinement (type int): 0' <<<"$(exrheader "$work/capped.exr")" ||
  { echo "set refinement 0 did not reach the exported render"; exit 1; }
# While the workers render, no UI frame stalls: the budget is 50 ms; the test holds 10x that
# (500 ms) so that a busy machine cannot break it. The benchmark figure is the log's maximum.
max_frame=$(sort -g "$work/frames.txt" | tail -1)
awk -v m="$max_frame" 'BEGIN { exit !(m < 0.5) }' || { echo "a UI frame took $max_frame s (bound 0.5 s)"; exit 1; }
echo "viewer smoke test passed: focus after click $focus m, $(wc -l < "$work/frames.txt") frames, slowest $max_frame s"
