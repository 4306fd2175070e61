#!/usr/bin/env bash
# Regenerate docs/benchmarks/: error against N for every method, error against time per frame
# (Pareto, with the physical limit of reading the map once), stability per sequence and method,
# the claims measured in the same run, the disk metric's scene in Cycles, error against N as
# Blender renders the rig (accuracy_disk.png) and the error-targeted N against the oracle N
# (error_target.png); rewrites README's Results block, each part stamped with when it was measured.
#   bash scripts/benchmarks.sh                          # full run (hours on a shared 2-core machine)
#   bash scripts/benchmarks.sh --quick                  # smaller; writes out/benchmarks-quick/ instead
#   bash scripts/benchmarks.sh --parts disk,error_target  # some parts; the others read back, marked stale
# Other options go to benchmarks/run_all.py (--out DIR, --frames T, --maps K, --skip-accuracy,
# --no-readme, --replot, --tiny). matplotlib and scipy are used here only, at benchmark time.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
exec "$VEM_PY" benchmarks/run_all.py "$@"
