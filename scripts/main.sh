#!/usr/bin/env bash
# The main job on a bundled default: sets everything up (first run only), then runs the whole
# pipeline headless — a 3 s VEM sequence made on the fly from a bundled HDRI (a camera pan
# with a setting sun and 100 Hz fluorescent flicker, 25 fps) → sampled and FIR-filtered sun
# lamps → a baked rig in a .blend → a few frames rendered with Cycles → renders and a power
# chart in the output folder it prints last (default out/pipeline). Options: --help.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
exec "$VEM_PY" -m vem_eval.demo_job "$@"
