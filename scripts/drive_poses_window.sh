#!/usr/bin/env bash
# Drive the window's Poses panel with real X events (xdotool on Xvfb) and save screenshots.
#   scripts/drive_poses_window.sh OUT_FOLDER
# Keeps the rest cage as a pose, drags the right hand's handle up, keeps that, goes back
# to pose 1, scrubs the timeline half way, plays, undoes the play: a screenshot (and the
# model's state as JSON) after each step in OUT_FOLDER.
set -euo pipefail
out="$(realpath "${1:?usage: drive_poses_window.sh OUT_FOLDER}")"
mkdir -p "$out"
cd "$(dirname "$0")/.."
display=":$((90 + RANDOM % 9))"
Xvfb "$display" -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null || true' EXIT
sleep 1
export DISPLAY="$display" QT_QPA_PLATFORM=xcb
python3 scripts/drive_poses_window.py "$out" &
app=$!
for _ in $(seq 1 120); do [ -f "$out/geometry.json" ] && break; sleep 0.5; done
g() { python3 -c "import json,sys; v=json.load(open('$out/geometry.json'))['$1']; print(v[0], v[1])"; }
shot() { touch "$out/$1.request"; for _ in $(seq 1 50); do [ -f "$out/$1.json" ] && return; sleep 0.2; done; }
click() { xdotool mousemove $(g "$1") click 1; sleep 0.5; }

xdotool mousemove $(g plotter) click 1; sleep 0.3   # the window gets the keyboard
xdotool key 3; sleep 0.3                             # handles mode
click keep                                          # pose 1: the rest cage, 0 s
read -r hx hy <<<"$(g hand)"
xdotool mousemove "$hx" "$hy"; sleep 0.2; xdotool mousedown 1; sleep 0.2
for k in 1 2 3 4 5 6; do xdotool mousemove $((hx - 8 * k)) $((hy - 12 * k)); sleep 0.1; done
xdotool mouseup 1; sleep 0.5                        # the right hand raised
click keep                                          # pose 2, 1 s
shot 1_two_poses
click list_row_0; click go                          # back to pose 1
shot 2_back_to_pose_1
read -r lx ly <<<"$(g slider_left)"; read -r rx ry <<<"$(g slider_right)"
xdotool mousemove "$lx" "$ly"; sleep 0.2; xdotool mousedown 1; sleep 0.2
for k in 1 2 3 4 5; do xdotool mousemove $((lx + (rx - lx) * k / 10)) "$ly"; sleep 0.1; done
xdotool mouseup 1; sleep 0.5                        # the timeline half way
shot 3_scrubbed_half_way
click play; sleep 3                                 # plays to pose 2 (1 s) and stops
shot 4_played
xdotool mousemove $(g plotter) click 1; sleep 0.2; xdotool key ctrl+z; sleep 0.5
shot 5_play_undone
touch "$out/quit.request"
wait "$app" || true
ls "$out"
