#!/usr/bin/env bash
# Runs the real acego-view GUI under Xvfb (software Vulkan via Mesa lavapipe) and saves a
# screenshot of the whole screen: tests/screenshot.sh [OUT.png] [PATH] [SECONDS]
set -euo pipefail
out="${1:-target/screenshot.png}"
path="${2:-}"
wait_s="${3:-20}"
bin="${ACEGO_VIEW_BIN:-target/debug/acego-view}"
display=":$((90 + RANDOM % 9))"
Xvfb "$display" -screen 0 1480x920x24 -nolisten tcp >/dev/null 2>&1 &
xvfb=$!
trap 'kill $app $xvfb 2>/dev/null || true' EXIT
sleep 1
DISPLAY="$display" WINIT_UNIX_BACKEND=x11 "$bin" ${path:+"$path"} >/tmp/acego-gui.log 2>&1 &
app=$!
sleep "$wait_s"
kill -0 "$app" 2>/dev/null || { echo "the GUI exited early:"; cat /tmp/acego-gui.log; exit 1; }
DISPLAY="$display" import -window root "$out"
echo "saved $out"
