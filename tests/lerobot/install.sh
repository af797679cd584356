#!/usr/bin/env bash
# Install the LeRobot library (the judge of what acego-view writes) in a Python 3.12 venv.
# Measured here: about 95 s from PyPI and 5.4 GB (torch with CUDA wheels; it runs on CPU).
# Usage: tests/lerobot/install.sh [VENV]   (default: ~/.cache/acego-view-lerobot)
# Then: ACEGO_LEROBOT_PYTHON=VENV/bin/python cargo test -p acego-view --test cli_export
set -euo pipefail
venv="${1:-$HOME/.cache/acego-view-lerobot}"
# The first Python 3.12 that runs: a pyenv shim for a version that is not selected exists on
# PATH but fails (exit 127), so every candidate is tried, not just found.
py=""
for c in "$(command -v python3.12 || true)" "$HOME"/.pyenv/versions/3.12*/bin/python3.12 /usr/bin/python3.12; do
  if [ -n "$c" ] && [ -x "$c" ] && "$c" -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null; then
    py="$c"; break
  fi
done
[ -n "$py" ] || { echo "no Python 3.12 found (LeRobot 0.6.1 needs it)"; exit 1; }
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import lerobot" 2>/dev/null; then
  "$py" -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check 'lerobot[dataset]==0.6.1'
fi
"$venv/bin/python" -c "import lerobot, sys; print('lerobot', lerobot.__version__, 'in', sys.prefix)"
