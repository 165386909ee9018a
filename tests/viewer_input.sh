#!/usr/bin/env bash
# The viewer driven by real input events under Xvfb (xdotool). The script only waits, exports
# and takes screenshots; what changes the render is the mouse and the keyboard:
#   1. dragging the focus slider moves the focus far from the scene camera's 2.901 m;
#   2. on the depth view, a press focuses on the near cube and a drag up moves the focus;
#   3. the O key draws the sample overlay: the screenshot changes.
set -euo pipefail
viewer=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/script.txt" <<SCRIPT
screenshot $work/ready.png
wait seconds 5
export $work/slider.exr
view depth
wait seconds 6
export $work/drag.exr
view beauty
wait seconds 1
screenshot $work/plain.png
wait seconds 4
screenshot $work/overlay.png
quit
SCRIPT
cat > "$work/drive.sh" <<DRIVE
"$viewer" "$source_dir/assets/scenes/cubes/cubes.gltf" --width 320 --height 240 --script "$work/script.txt" > "$work/log.txt" 2>&1 &
pid=\$!
# The script's first screenshot is taken once the scene has loaded: time the input from it.
for i in \$(seq 1 600); do [ -s "$work/ready.png" ] && break; sleep 0.1; done
sleep 1
# The focus slider (panel at the left): press right of its knob and drag further right.
xdotool mousemove 170 89
xdotool mousedown 1
for i in 1 2 3 4 5; do xdotool mousemove_relative -- 8 0; sleep 0.05; done
xdotool mouseup 1
sleep 3.5
# The image spans x 340..1280: press on the near grey cube of the depth view, drag up 100 px.
xdotool mousemove 560 560
xdotool mousedown 1
for i in 1 2 3 4 5 6 7 8 9 10; do xdotool mousemove_relative -- 0 -10; sleep 0.05; done
xdotool mouseup 1
# The script takes its plain screenshot 12 s after the scene loads, the other 4 s later.
sleep 8.5
xdotool key o
wait \$pid
echo \$? > "$work/rc"
DRIVE
xvfb-run -a -s '-screen 0 1280x720x24' bash "$work/drive.sh"
cat "$work/log.txt"
rc=$(cat "$work/rc")
[ "$rc" = 0 ] || { echo "viewer exited with $rc"; exit 1; }
focus_of() { exrheader "$1" | sed -n 's/^focusDistance (type float): //p'; }
slider=$(focus_of "$work/slider.exr")
drag=$(focus_of "$work/drag.exr")
awk -v f="$slider" 'BEGIN { exit !(f > 4.0) }' || { echo "the slider drag did not move the focus (focus $slider m)"; exit 1; }
# The press focused on the near cube (about 1 m) and the 100 px drag multiplied that by e^1.
awk -v f="$drag" 'BEGIN { exit !(f > 1.5 && f < 4.0) }' || { echo "press and drag on the depth view did not set the focus (focus $drag m)"; exit 1; }
cmp -s "$work/plain.png" "$work/overlay.png" && { echo "the O key did not draw the sample overlay"; exit 1; }
echo "viewer input test passed: focus $slider m after the slider drag, $drag m after press and drag on the depth view; overlay drawn"
