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
. scripts/common.sh
site="$PWD/target/web"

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
    "$(target_dir)/wasm32-unknown-unknown/web/svdag.wasm"
  cp web/index.html web/worker.js "$site/"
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
  { command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; } || apt_install web.sh chromium chromium-driver || exit 1
  command -v xvfb-run >/dev/null 2>&1 || apt_install web.sh xvfb xauth || exit 1
  ensure_lavapipe web.sh
  build
  svdag_venv "numpy, PIL" numpy pillow
  cargo build -q -p svdag-viewer --bin svdag --locked
  ensure_runtime_dir
  "$venv/bin/python" scripts/web_test.py --site "$site" --svdag "$(target_dir)/debug/svdag" \
    --drop tests/fixtures/models/bunny.obj "$@"
}

case "${1:-}" in
  build) build ;;
  serve) shift; serve "$@" ;;
  test) shift; web_test "$@" ;;
  *) echo "usage: bash scripts/web.sh build|serve [PORT]|test"; exit 2 ;;
esac
