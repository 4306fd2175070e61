#!/usr/bin/env bash
# All tests: sets everything up (first run only), then runs pytest over tests/ — the Python
# suite, the standalone C tests plain and under ASan + UBSan, the bounded fuzz run, and the
# extension build/install test. Extra arguments go to pytest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
# Paths among the arguments (tests/test_x.py, tests/test_x.py::name) replace the default
# "tests", so a part of the suite runs alone; options alone (-k, -m, -x) apply to all of it.
TARGETS=(tests)
for a in "$@"; do
  if [[ "$a" != -* && -e "${a%%::*}" ]]; then TARGETS=(); break; fi
done
set +e
"$VEM_PY" -m pytest -q -p no:cacheprovider "${TARGETS[@]}" "$@"
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
  echo "scripts/test.sh: pytest collected no tests — that is a failure" >&2
  exit 1
fi
exit "$rc"
