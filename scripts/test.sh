#!/usr/bin/env bash
# All tests: sets everything up (first run only), then runs pytest over tests/ — the Python
# suite, the standalone C tests plain and under ASan + UBSan, the bounded fuzz run, and the
# extension build/install test. Extra arguments go to pytest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
set +e
"$VEM_PY" -m pytest -q -p no:cacheprovider tests "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "scripts/test.sh: pytest collected no tests — that is a failure" >&2
  exit 1
fi
exit "$rc"
