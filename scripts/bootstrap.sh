#!/usr/bin/env bash
# Idempotent set-up for a fresh machine: a local virtual environment from the one pinned
# constraints file, then the native module built and installed into it.
# Nothing is reinstalled when constraints.txt and native/ are unchanged (stamp files hold
# their hashes). Sourced by scripts/main.sh and scripts/test.sh; prints only when it acts.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
PY_BOOT="${PYTHON:-python3.11}"
command -v "$PY_BOOT" >/dev/null 2>&1 || PY_BOOT=python3

hash_of() { (cd "$ROOT" && find "$@" -type f ! -name '*.pyc' ! -path '*/build/*' ! -path '*/__pycache__/*' -print0 \
             | sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1); }

# One set-up at a time (parallel test runs share .venv and native/build).
mkdir -p "$VENV"
exec 9>"$VENV/.bootstrap.lock"
flock 9

if [ ! -x "$VENV/bin/python" ]; then
  echo "[bootstrap] creating $VENV with $("$PY_BOOT" --version)" >&2
  "$PY_BOOT" -m venv "$VENV"
fi
PY="$VENV/bin/python"
"$PY" -c 'import sys; assert sys.version_info[:2] == (3, 11), "vem-lights needs Python 3.11 (bpy 5.0.1), got %s" % sys.version' 

DEPS_HASH="$(sha256sum "$ROOT/constraints.txt" | cut -d' ' -f1)"
if [ "$(cat "$VENV/.deps-stamp" 2>/dev/null)" != "$DEPS_HASH" ]; then
  echo "[bootstrap] installing pinned dependencies (constraints.txt)" >&2
  "$PY" -m pip install --disable-pip-version-check -q -r "$ROOT/constraints.txt"
  echo "$DEPS_HASH" > "$VENV/.deps-stamp"
  rm -f "$VENV/.native-stamp"
fi

NATIVE_HASH="$(hash_of native/include native/src native/python native/setup.py native/pyproject.toml)"
if [ "$(cat "$VENV/.native-stamp" 2>/dev/null)" != "$NATIVE_HASH" ]; then
  echo "[bootstrap] building the native module (native/)" >&2
  rm -rf "$ROOT/native/build" "$ROOT/native/"*.egg-info
  "$PY" -m pip install --disable-pip-version-check -q --no-deps --no-build-isolation "$ROOT/native"
  rm -rf "$ROOT/native/build" "$ROOT/native/"*.egg-info
  echo "$NATIVE_HASH" > "$VENV/.native-stamp"
fi
# The project itself, importable from any folder with this environment's python (a path entry
# for the checkout, so edits need no reinstall), and the `vem-lights` command beside it.
SITE="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
if [ "$(cat "$SITE/vem_lights_checkout.pth" 2>/dev/null)" != "$ROOT" ]; then
  echo "$ROOT" > "$SITE/vem_lights_checkout.pth"
fi
if [ ! -x "$VENV/bin/vem-lights" ] || ! grep -q "$ROOT" "$VENV/bin/vem-lights"; then
  printf '#!%s\n# %s\nimport sys\nfrom vem_lights.cli import main\nsys.exit(main())\n' "$PY" "$ROOT" > "$VENV/bin/vem-lights"
  chmod +x "$VENV/bin/vem-lights"
fi
flock -u 9
export VEM_PY="$PY"
