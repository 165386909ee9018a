#!/usr/bin/env bash
# The viewer driven by real input events under Xvfb (xdotool), on the cubes scene:
#  1. dragging the focus slider to the left moves the focus nearer, and the in-focus band of the
#     density view (read back from the screenshots) moves with it;
#  2. a left click on the image focuses on the surface under the cursor;
#  3. on the depth view, a press and a drag down move the focus nearer, from the focus it had (the
#     press does not first focus on the surface under it).
# The script only waits, screenshots and exports: what changes the focus is the mouse. The
# mouse waits for a flag file the script's `wait file` is blocked on, so no step depends on how
# fast the machine is. The pointer moves, then presses only once the viewer has drawn a frame
# with it there (the script's screenshot after the move is the sign), and a drag's press, moves
# and release each wait for such a frame: a press in the same frame
# as the move would be judged by where the pointer was before (over the panel, which takes the
# mouse), which happened under AddressSanitizer on a loaded machine. Each export waits for a
# pass of the render the mouse started, since an export writes the render on screen.
set -euo pipefail
viewer=$1
source_dir=$2
screenshot_check=$3
work=$(mktemp -d)
# FDOF_TEST_KEEP=DIR keeps the screenshots and exports there, to look at.
trap '[ -n "${FDOF_TEST_KEEP:-}" ] && mkdir -p "$FDOF_TEST_KEEP" && cp "$work"/*.png "$work"/*.exr "$FDOF_TEST_KEEP"/ 2>/dev/null; rm -rf "$work"' EXIT
cat > "$work/script.txt" <<SCRIPT
view density
wait passes 2
screenshot $work/before.png
export $work/before.exr
wait file $work/slid 120
wait seconds 0.5
wait passes 2
screenshot $work/after.png
export $work/after.exr
view beauty
wait file $work/moved1 120
wait seconds 0.2
screenshot $work/ack1.png
wait file $work/click_pressed 120
wait seconds 0.2
screenshot $work/ack1b.png
wait file $work/clicked 120
wait seconds 0.5
wait passes 1
export $work/clicked.exr
view depth
wait file $work/moved2 120
wait seconds 0.2
screenshot $work/ack2.png
wait file $work/pressed 120
wait seconds 0.2
screenshot $work/ack3.png
wait file $work/moved3 120
wait seconds 0.2
screenshot $work/ack4.png
wait file $work/dragged 120
wait seconds 0.5
wait passes 1
export $work/dragged.exr
quit
SCRIPT
# The window is 1280x720 and the panel 340 px wide; the 320x240 image is fitted at zoom 2.9375
# into x 340..1280, y 7..712. The focus slider is the panel's first control, at y 76, x 8..228.
cat > "$work/drive.sh" <<DRIVE
"$viewer" "$source_dir/assets/scenes/cubes/cubes.gltf" --width 320 --height 240 --script "$work/script.txt" > "$work/log.txt" 2>&1 &
pid=\$!
wait_for() { for i in \$(seq 1 600); do [ -e "\$1" ] && return 0; kill -0 \$pid 2>/dev/null || return 1; sleep 0.1; done; return 1; }
if wait_for "$work/before.exr"; then
  sleep 0.5
  # 1. Press on the focus slider and drag its grab left, to about 1.5 m (the track spans half
  #    the nearest depth, 0.44 m, to 1.25 times the farthest, 10 m, on a log scale).
  xdotool mousemove 150 76; sleep 0.3; xdotool mousedown 1
  for x in 140 130 120 110 100 95; do xdotool mousemove \$x 76; sleep 0.05; done
  xdotool mouseup 1
  sleep 0.3
  touch "$work/slid"
fi
if wait_for "$work/after.exr"; then
  sleep 0.5
  # 2. Click the back wall at image pixel (258, 48).
  xdotool mousemove 1100 150
  touch "$work/moved1"
  wait_for "$work/ack1.png"
  xdotool mousedown 1
  touch "$work/click_pressed"
  wait_for "$work/ack1b.png"
  xdotool mouseup 1
  sleep 0.3
  touch "$work/clicked"
fi
if wait_for "$work/clicked.exr"; then
  sleep 0.5
  # 3. On the depth view: press on the grey cube (image pixel 75, 188) and drag down 100 px.
  xdotool mousemove 560 560
  touch "$work/moved2"
  wait_for "$work/ack2.png"
  xdotool mousedown 1
  touch "$work/pressed"
  wait_for "$work/ack3.png"
  for i in 1 2 3 4 5 6 7 8 9 10; do xdotool mousemove_relative -- 0 10; sleep 0.05; done
  touch "$work/moved3"
  wait_for "$work/ack4.png"
  xdotool mouseup 1
  sleep 0.3
  touch "$work/dragged"
fi
wait \$pid
echo \$? > "$work/rc"
DRIVE
xvfb-run -a -s '-screen 0 1280x720x24' bash "$work/drive.sh"
cat "$work/log.txt"
rc=$(cat "$work/rc")
[ "$rc" = 0 ] || { echo "viewer exited with $rc"; exit 1; }
focus_of() { exrheader "$1" | sed -n 's/^focusDistance (type float): //p'; }
before=$(focus_of "$work/before.exr")
after=$(focus_of "$work/after.exr")
clicked=$(focus_of "$work/clicked.exr")
dragged=$(focus_of "$work/dragged.exr")
echo "focus: start $before m, after the slider drag $after m, after the click $clicked m, after press and drag $dragged m"

# 1. The drag moved the focus well in front of the start.
awk -v b="$before" -v a="$after" 'BEGIN { exit !(a < 0.6 * b) }' || { echo "the slider drag did not move the focus nearer"; exit 1; }
"$screenshot_check" band "$work/before.png" "$before" "$work/after.png" "$after" "$work/before.exr"

# 2. The click focused on the wall's depth at that pixel (the Z layer, through the lens centre).
"$screenshot_check" depth-at "$work/after.exr" 258 48 > "$work/wall_depth.txt"
wall=$(cat "$work/wall_depth.txt")
awk -v f="$clicked" -v z="$wall" 'BEGIN { exit !(f > 0.97 * z && f < 1.03 * z) }' || { echo "the click focused at $clicked m, not on the wall at $wall m"; exit 1; }

# 3. The drag multiplied the focus it had, the wall's, by e^-1 (1% per window pixel): the press
#    did not first focus on the grey cube under it (about 1 m).
awk -v f="$dragged" -v c="$clicked" 'BEGIN { w = c * exp(-1); exit !(f > 0.95 * w && f < 1.05 * w) }' || { echo "the press and drag did not move the focus from the wall's by e^-1 (focus $dragged m)"; exit 1; }
echo "viewer input test passed"
