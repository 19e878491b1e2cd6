#!/usr/bin/env bash
# The viewer in a browser (issue 13): wasm32 + WebGPU, the same egui app as the desktop viewer.
#
#   bash scripts/web.sh build          # writes the site to target/web/ (index.html, svdag.js, svdag_bg.wasm)
#   bash scripts/web.sh serve [PORT]   # serves target/web/ on http://127.0.0.1:PORT (default 8080) only
#   bash scripts/web.sh test           # builds, then drives headless Chromium through WebDriver (scripts/web_test.py)
#
# It installs what it needs when missing: the wasm32-unknown-unknown target (rustup),
# wasm-bindgen-cli at the version of the wasm-bindgen crate in Cargo.lock (cargo install), and
# for `test` Debian's chromium and chromium-driver, xvfb (the native screenshot it compares with)
# and a Python venv with NumPy and Pillow (target/venv, or $SVDAG_VENV, the one scripts/test.sh uses).
set -euo pipefail
cd "$(dirname "$0")/.."
target_dir=$(cargo metadata --format-version 1 --no-deps --locked | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
site="$PWD/target/web"

apt_install() {
  local need=("$@")
  if command -v apt-get >/dev/null 2>&1 && { [ "$(id -u)" = 0 ] || command -v sudo >/dev/null 2>&1; }; then
    local sudo_cmd=""; [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
    echo "web.sh: installing ${need[*]}"
    $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null || true
    $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  else
    echo "web.sh: missing ${need[*]} (Debian: apt-get install ${need[*]})"; exit 1
  fi
}

build() {
  rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
  local version
  version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
  if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $version"; then
    echo "web.sh: installing wasm-bindgen-cli $version (the wasm-bindgen of Cargo.lock)"
    # Not --locked: the registry here lacks one of its locked dependencies' versions.
    cargo install -q wasm-bindgen-cli --version "$version"
  fi
  cargo build --profile web --target wasm32-unknown-unknown -p svdag-viewer --bin svdag --locked
  rm -rf "$site"; mkdir -p "$site"
  wasm-bindgen --target web --no-typescript --out-dir "$site" --out-name svdag \
    "$target_dir/wasm32-unknown-unknown/web/svdag.wasm"
  cp web/index.html "$site/"
  local raw gz
  raw=$(stat -c %s "$site/svdag_bg.wasm"); gz=$(gzip -9 -c "$site/svdag_bg.wasm" | wc -c)
  echo "web.sh: wrote $site (svdag_bg.wasm $raw bytes, $gz gzipped; svdag.js $(stat -c %s "$site/svdag.js") bytes)"
}

serve() {
  local port=${1:-8080}
  [ -f "$site/index.html" ] || build
  echo "web.sh: http://127.0.0.1:$port/"
  exec python3 -m http.server --bind 127.0.0.1 --directory "$site" "$port"
}

web_test() {
  command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1 || apt_install chromium chromium-driver
  command -v xvfb-run >/dev/null 2>&1 || apt_install xvfb xauth
  ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || apt_install mesa-vulkan-drivers
  build
  local venv=${SVDAG_VENV:-$PWD/target/venv}
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/python" -c 'import numpy, PIL' 2>/dev/null || "$venv/bin/pip" install -q --disable-pip-version-check numpy pillow
  cargo build -q -p svdag-viewer --bin svdag --locked
  if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
    XDG_RUNTIME_DIR=$(mktemp -d); chmod 700 "$XDG_RUNTIME_DIR"; export XDG_RUNTIME_DIR
  fi
  "$venv/bin/python" scripts/web_test.py --site "$site" --svdag "$target_dir/debug/svdag" \
    --drop tests/fixtures/models/bunny.obj "$@"
}

case "${1:-}" in
  build) build ;;
  serve) shift; serve "$@" ;;
  test) shift; web_test "$@" ;;
  *) echo "usage: bash scripts/web.sh build|serve [PORT]|test"; exit 2 ;;
esac
