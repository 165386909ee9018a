#!/usr/bin/env bash
# The viewer driven by real input events under Xvfb (xdotool): a press on the depth view focuses
# on the surface under the cursor, and dragging up moves the focus farther. The script only
# waits and exports, so what changes the focus is the mouse.
set -euo pipefail
viewer=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/script.txt" <<SCRIPT
view depth
wait seconds 10
export $work/after.exr
quit
SCRIPT
cat > "$work/drive.sh" <<DRIVE
"$viewer" "$source_dir/assets/scenes/cubes/cubes.gltf" --width 320 --height 240 --script "$work/script.txt" > "$work/log.txt" 2>&1 &
pid=\$!
sleep 4
# The image spans x 340..1280 (the panel is 340 px wide): press on the grey cube, drag up 100 px.
xdotool mousemove 560 560
xdotool mousedown 1
for i in 1 2 3 4 5 6 7 8 9 10; do xdotool mousemove_relative -- 0 -10; sleep 0.05; done
xdotool mouseup 1
wait \$pid
echo \$? > "$work/rc"
DRIVE
xvfb-run -a -s '-screen 0 1280x720x24' bash "$work/drive.sh"
cat "$work/log.txt"
rc=$(cat "$work/rc")
[ "$rc" = 0 ] || { echo "viewer exited with $rc"; exit 1; }
focus=$(exrheader "$work/after.exr" | sed -n 's/^focusDistance (type float): //p')
# The press focused on the near cube (about 1 m), and the 100 px drag multiplied that by
# e^1 = 2.72: the focus is neither the scene camera's 2.901 m nor the cube's depth.
awk -v f="$focus" 'BEGIN { exit !(f > 1.5 && f < 6.0 && (f < 2.85 || f > 2.95)) }' || { echo "the mouse did not move the focus as expected (focus $focus m)"; exit 1; }
echo "viewer input test passed: focus after press and drag $focus m"
