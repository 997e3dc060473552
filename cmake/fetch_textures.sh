#!/bin/sh
# Installs the photographs that Debian's scikit-image package ships (brick, gravel, grass,
# coffee, ...) as textures for the rgbdvio simulator, without needing Python:
#   cmake/fetch_textures.sh [DEST]      (default /usr/local/share/rgbdvio/textures)
# `apt-get download` fetches python3-skimage into a temporary folder, `dpkg -x` unpacks it there
# and the data images are copied into DEST. Idempotent: quiet and offline when DEST already holds
# them. The simulator reads DEST through SceneOptions::texture_dir or $RGBDVIO_TEXTURE_DIR.
set -eu

DEST="${1:-/usr/local/share/rgbdvio/textures}"
IMAGES="astronaut.png brick.png camera.png chelsea.png coffee.png coins.png color.png grass.png
gravel.png hubble_deep_field.jpg ihc.png logo.png moon.png motorcycle_left.png motorcycle_right.png
page.png retina.jpg rocket.jpg text.png"

# Three of the photographs carry an ICC profile that libpng warns about on every load
# ("iCCP: known incorrect sRGB profile"). Re-encoding them with OpenCV keeps the pixels and
# drops the profile (only when Debian's python3-opencv is there; the warnings are harmless).
strip_profiles() {
  [ -x /usr/bin/python3 ] || return 0
  [ -f "$DEST/.profiles_stripped" ] && return 0
  /usr/bin/python3 - "$DEST" <<'PY' 2>/dev/null || return 0
import sys, os, cv2
dest = sys.argv[1]
for name in ("astronaut.png", "chelsea.png", "page.png"):
    path = os.path.join(dest, name)
    if os.path.exists(path):
        image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
        if image is not None:
            cv2.imwrite(path, image)
open(os.path.join(dest, ".profiles_stripped"), "w").write("re-encoded without their ICC profiles\n")
PY
}

missing=""
for f in $IMAGES; do
  [ -s "$DEST/$f" ] || missing="$missing $f"
done
if [ -z "$missing" ]; then
  strip_profiles
  exit 0
fi

for tool in apt-get dpkg; do
  command -v "$tool" >/dev/null 2>&1 || { echo "fetch_textures.sh: '$tool' not found (Debian/Ubuntu only)" >&2; exit 1; }
done

TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
chmod 755 "$TMP"  # apt-get download may run as the unprivileged _apt user
if ! (cd "$TMP" && apt-get download -q python3-skimage >"$TMP/apt.log" 2>&1); then
  echo "fetch_textures.sh: 'apt-get download python3-skimage' failed (run 'apt-get update'?):" >&2
  tail -n 5 "$TMP/apt.log" >&2
  exit 1
fi
deb="$(ls "$TMP"/python3-skimage_*.deb 2>/dev/null | head -n 1)"
[ -n "$deb" ] || { echo "fetch_textures.sh: no python3-skimage .deb was downloaded" >&2; exit 1; }
dpkg -x "$deb" "$TMP/x"
data="$(find "$TMP/x" -type d -path '*/skimage/data' | head -n 1)"
[ -n "$data" ] || { echo "fetch_textures.sh: skimage/data not found in $deb" >&2; exit 1; }

mkdir -p "$DEST"
copied=0
for f in $missing; do
  if [ -s "$data/$f" ]; then
    cp "$data/$f" "$DEST/$f"
    copied=$((copied + 1))
  else
    echo "fetch_textures.sh: $f is not in this version of python3-skimage (skipped)" >&2
  fi
done
strip_profiles
echo "fetch_textures.sh: installed $copied texture images into $DEST"
