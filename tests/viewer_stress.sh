#!/usr/bin/env bash
# The viewer itself under 1,000 random rapid changes while it renders: every parameter of the
# panel, views, the overlay, the method and clicks, one per frame (a seeded script). It must
# finish (ctest's timeout catches a deadlock), exit 0, and export a last image whose every
# layer is finite. The sanitizer build runs it too, for memory errors and leaks.
set -euo pipefail
viewer=$1
source_dir=$2
screenshot_check=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
awk -v seed=20261213 'BEGIN {
  srand(seed)
  split("beauty depth coc bandwidth density lens occlusion samples", views, " ")
  for (i = 0; i < 1000; ++i) {
    r = int(rand() * 13)
    if (r == 0) printf "set focus %.6g\n", 0.01 * exp(rand() * log(1e5))
    else if (r == 1) printf "set fstop %.4g\n", 0.5 * exp(rand() * log(128))
    else if (r == 2) printf "set aperture %.4g\n", (rand() < 0.2 ? 0 : 0.0001 * exp(rand() * log(2e4)))
    else if (r == 3) printf "set blades %d\n", (rand() < 0.3 ? 0 : 3 + int(rand() * 10))
    else if (r == 4) printf "set rotation %.1f\n", rand() * 360
    else if (r == 5) printf "set target-error %.4g\n", 0.02 * exp(rand() * log(40))
    else if (r == 6) printf "set max-image-spp %.4g\n", exp((rand() * 2 - 1) * log(64))
    else if (r == 7) printf "set max-lens-spp %d\n", 1 + int(rand() * 1024)
    else if (r == 8) printf "view %s\n", views[1 + int(rand() * 8)]
    else if (r == 9) printf "set overlay %d\n", int(rand() * 2)
    else if (r == 10) printf "method %s\n", (rand() < 0.5 ? "fourier" : "stratified")
    else if (r == 11) printf "set refinement %d\n", int(rand() * 2)
    else printf "click %d %d\n", int(rand() * 80), int(rand() * 60)
  }
}' > "$work/script.txt"
cat >> "$work/script.txt" <<SCRIPT
method fourier
set focus 2.9
set fstop 2.8
set target-error 0.4
wait passes 5
export $work/last.exr
quit
SCRIPT
# A click on the background (no surface) is reported as a script error; these clicks land on the
# cubes scene's floor or walls everywhere, so every line of the script succeeds.
xvfb-run -a -s '-screen 0 1280x720x24' sh -c "\"$viewer\" \"$source_dir/assets/scenes/cubes/cubes.gltf\" --width 80 --height 60 --script \"$work/script.txt\" --frame-log \"$work/frames.txt\" > \"$work/log.txt\" 2>&1; echo \$? > \"$work/rc\""
cat "$work/log.txt"
rc=$(cat "$work/rc")
[ "$rc" = 0 ] || { echo "viewer exited with $rc"; exit 1; }
frames=$(wc -l < "$work/frames.txt")
[ "$frames" -ge 1000 ] || { echo "only $frames frames for 1,000 commands"; exit 1; }
for layer in R G B A Z coc.Y bandwidth.Y density.Y lens_spp.Y lens_variance.Y occlusion.Y samples.Y; do
  read -r lo hi non_finite < <("$screenshot_check" layer-range "$work/last.exr" "$layer")
  [ "$non_finite" = 0 ] || { echo "layer $layer of the last export has $non_finite NaN or infinite values"; exit 1; }
done
echo "viewer stress test passed: 1,000 random changes in $frames frames, slowest $(sort -g "$work/frames.txt" | tail -1) s"
