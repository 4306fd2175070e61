#!/usr/bin/env bash
# Blender versions matrix: the built linux-x64 extension zip, installed with Blender's own
# installer into each supported release (bpy as a Python module), enabled, used (sample, bake,
# playback, one Cycles frame, one VEM Preview frame) and uninstalled (tests/blender_matrix_check.py).
#   bash scripts/blender_matrix.sh [ZIP]        (builds the zips when no ZIP is given)
# Each release gets its own virtual environment under $VEM_MATRIX_CACHE (default
# ~/.cache/vem-lights/blender-matrix), made from its "#matrix" line in constraints.txt and
# remade only when that line changes (a stamp holds its hash). Ends with "N passed, N failed".
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE="${VEM_MATRIX_CACHE:-$HOME/.cache/vem-lights/blender-matrix}"
mkdir -p "$CACHE"

ZIP="${1:-}"
if [ -z "$ZIP" ]; then
  DIST="$(mktemp -d)"
  trap 'rm -rf "$DIST"' EXIT
  ZIP="$(bash "$ROOT/scripts/build_extension.sh" "$DIST" | grep 'linux_x64\.zip$')"
fi

# The interpreter of one Python version: on PATH, else pyenv's newest install of it.
python_for() {
  if command -v "python$1" >/dev/null 2>&1 && "python$1" -c '' >/dev/null 2>&1; then
    echo "python$1"; return
  fi
  local v
  v="$(pyenv versions --bare 2>/dev/null | grep -E "^$1\.[0-9]+$" | sort -V | tail -1)"
  [ -n "$v" ] || { echo "blender_matrix: no Python $1 found" >&2; return 1; }
  echo "$(pyenv root)/versions/$v/bin/python$1"
}

passed=0; failed=0
while read -r _ release py pins; do
  venv="$CACHE/$release"
  want="$(echo "$py $pins" | sha256sum | cut -d' ' -f1)"
  exec 8>"$CACHE/.$release.lock"
  flock 8
  if [ "$(cat "$venv/.matrix-stamp" 2>/dev/null)" != "$want" ]; then
    echo "[matrix] Blender $release: creating $venv (Python $py; $pins)" >&2
    rm -rf "$venv"
    "$(python_for "$py")" -m venv "$venv"
    # shellcheck disable=SC2086  # the pins are separate words
    "$venv/bin/python" -m pip install -q --disable-pip-version-check --no-deps $pins
    echo "$want" > "$venv/.matrix-stamp"
  fi
  flock -u 8
  user="$(mktemp -d)"
  t0=$(date +%s)
  set +e
  out="$(cd "$ROOT" && BLENDER_USER_RESOURCES="$user" "$venv/bin/python" tests/blender_matrix_check.py "$ZIP" 2>&1)"
  rc=$?
  set -e
  t1=$(date +%s)
  rm -rf "$user"
  line="$(grep '^MATRIX ' <<<"$out" | tail -1 || true)"
  if [ "$rc" -eq 0 ] && [ -n "$line" ]; then
    passed=$((passed + 1))
    echo "[matrix] Blender $release: passed in $((t1 - t0)) s — ${line#MATRIX }"
  else
    failed=$((failed + 1))
    echo "[matrix] Blender $release: FAILED (exit $rc) in $((t1 - t0)) s" >&2
    tail -40 <<<"$out" >&2
  fi
done < <(grep '^#matrix ' "$ROOT/constraints.txt")
echo "blender_matrix: $passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
