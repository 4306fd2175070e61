#!/usr/bin/env bash
# The main job on a bundled default: sets everything up (first run only), then samples a
# bundled HDRI from the bpy wheel into lights and writes the rig JSON and a PNG of the
# lights over the map into the output folder it prints (default out/demo).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
exec "$VEM_PY" -m vem_lights demo "$@"
