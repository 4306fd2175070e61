#!/usr/bin/env bash
# Regenerate docs/benchmarks/: error against N for every method, error against
# time per frame (Pareto, with the physical limit of reading the map once), stability per
# sequence and method, and the claims measured in the same run; rewrites README's Results block.
#   bash scripts/benchmarks.sh            # full run (tens of minutes on a shared 2-core machine)
#   bash scripts/benchmarks.sh --quick    # a few minutes; writes out/benchmarks-quick/ instead
# Other options go to benchmarks/run_all.py (--out DIR, --frames T, --maps K, --skip-accuracy,
# --no-readme, --tiny). matplotlib and scipy are used here only, at benchmark time.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
exec "$VEM_PY" benchmarks/run_all.py "$@"
