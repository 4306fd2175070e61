#!/usr/bin/env bash
# Builds the installable extension zip with Blender's own tool (build, then validate):
#   dist/vem_lights-<version>.zip
# Stages the add-on package (vem_lights/ at the zip root, as Blender expects), presets/,
# the manifest and the wheels it names: the native cp311-abi3 wheel built from native/ and
# the third-party wheels pinned in constraints.txt.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
STAGE="$(mktemp -d)/vem_lights"  # private, so parallel builds do not collide
trap 'rm -rf "$(dirname "$STAGE")"' EXIT
DIST="${1:-$ROOT/dist}"
BLENDER_EXT="$("$VEM_PY" -c 'import importlib.util,os; s=importlib.util.find_spec("bpy"); print(os.path.join(list(s.submodule_search_locations)[0],"5.0","scripts","addons_core","bl_pkg","cli","blender_ext.py"))')"
WHEEL_CACHE="$ROOT/build/wheel-cache"

mkdir -p "$STAGE/wheels" "$DIST" "$WHEEL_CACHE"
cp -r "$ROOT/vem_lights/." "$STAGE/"
cp -r "$ROOT/presets" "$STAGE/presets"
cp "$ROOT/blender_manifest.toml" "$STAGE/"
find "$STAGE" -name __pycache__ -prune -exec rm -rf {} +

# The native wheel, built from the current sources (under the set-up lock: it builds in native/).
exec 9>"$ROOT/.venv/.bootstrap.lock"
flock 9
"$VEM_PY" -m pip wheel -q --disable-pip-version-check --no-deps --no-build-isolation "$ROOT/native" -w "$STAGE/wheels"
rm -rf "$ROOT/native/build" "$ROOT/native/"*.egg-info

# Third-party wheels at the pinned versions (kept in a cache between builds).
pin() { grep -i "^$1==" "$ROOT/constraints.txt" | head -1; }
REQS=("$(pin OpenEXR)" "$(pin opencv-contrib-python-headless)")
# Render on Farm (vem_lights/farm): dask, distributed and their dependencies, at the pins.
for name in dask distributed click cloudpickle fsspec importlib_metadata Jinja2 lazy-importer locket \
            packaging partd sortedcontainers tblib toolz zict zipp psutil msgpack PyYAML MarkupSafe tornado; do
  REQS+=("$(pin "$name")")
done
for req in "${REQS[@]}"; do
  "$VEM_PY" -m pip download -q --disable-pip-version-check --no-deps --only-binary=:all: \
    --python-version 3.11 --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 \
    --platform manylinux2014_x86_64 "$req" -d "$WHEEL_CACHE"
done
flock -u 9
"$VEM_PY" - "$ROOT/blender_manifest.toml" "$WHEEL_CACHE" "$STAGE/wheels" <<'PY'
import os, shutil, sys, tomllib
manifest, cache, dest = sys.argv[1:]
with open(manifest, "rb") as f:
    wheels = tomllib.load(f)["wheels"]
for w in wheels:
    name = os.path.basename(w)
    if os.path.exists(os.path.join(dest, name)):
        continue
    src = os.path.join(cache, name)
    if not os.path.exists(src):
        sys.exit(f"build_extension: manifest names {name}, which was neither built nor downloaded; "
                 f"update blender_manifest.toml to the versions in constraints.txt")
    shutil.copy2(src, dest)
extra = set(os.listdir(dest)) - {os.path.basename(w) for w in wheels}
if extra:
    sys.exit(f"build_extension: wheels not named in the manifest: {sorted(extra)}")
PY

"$VEM_PY" "$BLENDER_EXT" build --source-dir "$STAGE" --output-dir "$DIST" --valid-tags="" >&2
ZIP="$(ls -t "$DIST"/vem_lights-*.zip | head -1)"
"$VEM_PY" "$BLENDER_EXT" validate "$ZIP" >&2
echo "$ZIP"
