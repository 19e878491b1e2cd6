#!/usr/bin/env bash
# The whole test suite, on a fresh machine: installs what the GPU and window tests need when it
# can (Debian: mesa-vulkan-drivers for the software Vulkan driver lavapipe, xvfb for the window
# test), then checks formatting and lints and runs every test of the workspace.
#
#   bash scripts/test.sh            # everything
#   SVDAG_SKIP_LINT=1 bash scripts/test.sh   # tests only
#   SVDAG_SKIP_PYTHON=1 bash scripts/test.sh # without the Python package (venv in target/venv, or $SVDAG_VENV)
#   SVDAG_SKIP_WEB=1 bash scripts/test.sh    # without the browser test (scripts/web.sh test)
set -euo pipefail
cd "$(dirname "$0")/.."

. scripts/common.sh

need=()
lavapipe_present || need+=(mesa-vulkan-drivers)
if ! command -v xvfb-run >/dev/null 2>&1; then need+=(xvfb xauth); fi
if [ ${#need[@]} -gt 0 ]; then
  apt_install test.sh "${need[@]}" || echo "test.sh: the GPU and window tests need ${need[*]}"
fi

# The Python package's tests (crates/svdag-python) run in a venv of their own: Python 3 and its
# venv module come from Debian when missing.
if [ -z "${SVDAG_SKIP_PYTHON:-}" ] && ! { command -v python3 >/dev/null 2>&1 && python3 -c 'import venv, ensurepip' 2>/dev/null; }; then
  apt_install test.sh python3 python3-venv || exit 1
fi

ensure_runtime_dir

# The Python crate's build script needs a Python interpreter: left out of the lints with the tests.
no_python=(); [ -z "${SVDAG_SKIP_PYTHON:-}" ] || no_python=(--exclude svdag-python)
if [ -z "${SVDAG_SKIP_LINT:-}" ]; then
  cargo fmt --all -- --check
  cargo clippy --workspace "${no_python[@]}" --all-targets --locked -- -D warnings
  RUSTDOCFLAGS="-D warnings" cargo doc --workspace "${no_python[@]}" --no-deps --locked -q
  # The core without its default features pulls no mesh loader.
  if cargo tree -p svdag-core --no-default-features -e normal --locked | grep -E '^.*(tobj|gltf|base64) v'; then
    echo "test.sh: svdag-core --no-default-features still depends on a mesh loader"; exit 1
  fi
  cargo check -p svdag-core --no-default-features --locked -q
  # The browser build's code (crates/viewer/src/web.rs and the wasm32 branches) stays lint-clean.
  rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
  cargo clippy -p svdag-viewer --target wasm32-unknown-unknown --locked -q -- -D warnings
fi
log=$(mktemp)
set +e
cargo test --workspace --exclude svdag-python --locked 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
set -e
if [ -z "${SVDAG_SKIP_PYTHON:-}" ]; then
  # The wheel as a user gets it (`pip install crates/svdag-python`, a release build by maturin),
  # tested against the CLI that `cargo test` just built.
  svdag_venv "maturin, pytest, trimesh, PIL, numpy, distributed" "maturin>=1.9.4,<2" pytest trimesh pillow numpy "dask[distributed]"
  set +e
  PATH="$venv/bin:$PATH" "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation --no-deps \
    --force-reinstall crates/svdag-python
  py_status=$?
  if [ "$py_status" = 0 ]; then
    SVDAG_CLI="$(target_dir)/debug/svdag" "$venv/bin/python" -m pytest -q -p no:cacheprovider crates/svdag-python/tests 2>&1 | tee -a "$log"
    py_status=${PIPESTATUS[0]}
  else
    echo "test result: FAILED. 0 passed; 1 failed; (the Python package did not build)" | tee -a "$log"
  fi
  set -e
  [ "$py_status" = 0 ] || status=$py_status
fi
if [ -z "${SVDAG_SKIP_WEB:-}" ]; then
  # The viewer in headless Chromium (WebGPU on SwiftShader) against the native one.
  set +e
  bash scripts/web.sh test
  web_status=$?
  set -e
  if [ "$web_status" = 0 ]; then echo "test result: ok. 1 passed; 0 failed; (the browser test)" >> "$log"
  else echo "test result: FAILED. 0 passed; 1 failed; (the browser test)" >> "$log"; status=$web_status; fi
fi
# One closing line for the whole suite, summed over every test binary and doctest run (pytest's
# closing line, "N passed, M failed, K skipped in T s", is counted the same way).
awk '/^test result:|^[0-9]+ (passed|failed|skipped).* in [0-9.]+s/ { for (i = 1; i <= NF; i++) { if ($(i) ~ /^passed[;,]?$/) p += $(i-1); if ($(i) ~ /^failed[;,]?$/) f += $(i-1); if ($(i) ~ /^(ignored|skipped)[;,]?$/) s += $(i-1) } }
     END { printf "tests: %d passed, %d failed, %d skipped\n", p, f, s }' "$log"
rm -f "$log"
exit "$status"
