#!/usr/bin/env bash
# Builds the installable extension zips, one per platform, with Blender's own tool
# (build --split-platforms, then validate each):
#   dist/vem_lights-<version>-{windows_x64,macos_arm64,macos_x64,linux_x64,linux_arm64}.zip
# Stages the add-on package (vem_lights/ at the zip root, as Blender expects), presets/, the
# manifest and the wheels (scripts/extension_wheels.py: the native core cross-compiled for each
# platform, the third-party wheels pinned in constraints.txt for each platform and Python).
# Prints the zip paths, one a line.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$ROOT/scripts/bootstrap.sh"
STAGE="$(mktemp -d)/vem_lights"  # private, so parallel builds do not collide
trap 'rm -rf "$(dirname "$STAGE")"' EXIT
DIST="${1:-$ROOT/dist}"
BLENDER_EXT="$("$VEM_PY" -c 'import importlib.util,os; s=importlib.util.find_spec("bpy"); print(os.path.join(list(s.submodule_search_locations)[0],"5.0","scripts","addons_core","bl_pkg","cli","blender_ext.py"))')"
WHEEL_CACHE="$ROOT/build/wheel-cache"
VERSION="$(sed -n 's/^version = "\(.*\)"/\1/p' "$ROOT/blender_manifest.toml")"

mkdir -p "$STAGE/wheels" "$DIST" "$WHEEL_CACHE"
cp -r "$ROOT/vem_lights/." "$STAGE/"
cp -r "$ROOT/presets" "$STAGE/presets"
cp "$ROOT/blender_manifest.toml" "$STAGE/"
find "$STAGE" -name __pycache__ -prune -exec rm -rf {} +

# The wheels of every platform and Python (scripts/extension_wheels.py; cached between builds),
# and their list written into the staged manifest.
exec 9>"$ROOT/.venv/.bootstrap.lock"
flock 9
"$VEM_PY" "$ROOT/scripts/extension_wheels.py" "$STAGE" "$WHEEL_CACHE" >/dev/null
flock -u 9

"$VEM_PY" "$BLENDER_EXT" build --source-dir "$STAGE" --output-dir "$DIST" --split-platforms --valid-tags="" >&2
for platform in windows_x64 macos_arm64 macos_x64 linux_x64 linux_arm64; do
  ZIP="$DIST/vem_lights-$VERSION-$platform.zip"
  [ -f "$ZIP" ] || { echo "build_extension: $ZIP was not built" >&2; exit 1; }
  "$VEM_PY" "$BLENDER_EXT" validate "$ZIP" >&2
  echo "$ZIP"
done
