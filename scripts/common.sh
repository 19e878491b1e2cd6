# Sourced by the scripts (test.sh, web.sh, bench_*.sh): what they each need from the machine.

# Installs Debian packages: `apt_install WHO PACKAGE...`; returns non-zero, saying why, when there
# is no apt-get or no root (or sudo) to run it, or when the install fails.
apt_install() {
  local who=$1; shift
  if command -v apt-get >/dev/null 2>&1 && { [ "$(id -u)" = 0 ] || command -v sudo >/dev/null 2>&1; }; then
    local sudo_cmd=""; [ "$(id -u)" = 0 ] || sudo_cmd="sudo"
    echo "$who: installing $*"
    $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null || true
    $sudo_cmd env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null \
      || { echo "$who: could not install $* (Debian: apt-get install $*)"; return 1; }
  else
    echo "$who: missing $* (Debian: apt-get install $*)"; return 1
  fi
}

# The Python venv the tests and benchmarks share (target/venv, or $SVDAG_VENV), made when missing,
# with the pip packages given when `python -c "import MODULES"` fails: `svdag_venv MODULES SPEC...`.
# Sets `venv`.
svdag_venv() {
  local modules=$1; shift
  venv=${SVDAG_VENV:-$PWD/target/venv}
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/python" -c "import $modules" 2>/dev/null || "$venv/bin/pip" install -q --disable-pip-version-check "$@"
}

# Cargo's target folder (CARGO_TARGET_DIR or the workspace's).
target_dir() {
  cargo metadata --format-version 1 --no-deps --locked | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])'
}

# awk functions for the colour build benchmarks' figures (put before a program:
# `awk "$AWK_QUANTILES"'...'`): `sort(v, n)` sorts v[1..n] in place, `q(v, n, p)` is the sorted
# v's quantile p (0.5 the median).
AWK_QUANTILES='
  function sort(v, n,   i, j, t) { for (i = 2; i <= n; i++) { t = v[i]; for (j = i - 1; j > 0 && v[j] > t; j--) v[j + 1] = v[j]; v[j + 1] = t } }
  function q(v, n, p) { return v[int(p * (n - 1)) + 1] }
'

# Seconds of one whole `svdag build` (wall clock, from bash's own timer), its output thrown away:
# `build_seconds SVDAG MESH DEPTH OUTPUT [ARG...]` (the colour build benchmarks).
build_seconds() {
  local svdag=$1 mesh=$2 depth=$3 output=$4 start end
  shift 4
  start=$(date +%s.%N)
  "$svdag" build "$mesh" -d "$depth" "$@" -o "$output" >/dev/null 2>&1
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN { printf "%.4f", b - a }'
}

# wgpu's Vulkan loader warns without a runtime directory.
ensure_runtime_dir() {
  if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
    XDG_RUNTIME_DIR=$(mktemp -d); chmod 700 "$XDG_RUNTIME_DIR"; export XDG_RUNTIME_DIR
  fi
}

# Whether Mesa's software Vulkan driver (lavapipe) is installed: its ICD file is what wgpu's Vulkan
# backend finds. Without it wgpu falls back to llvmpipe's OpenGL, whose frame times are not
# lavapipe's (2026-12-20: the colour bench's grey frames 25 % shorter there, its ratios larger).
lavapipe_present() {
  ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1
}

# Lavapipe, installed when missing (`ensure_lavapipe WHO`), or the script stops: what needs it (the
# browser test, the GPU benchmarks) would otherwise run on another backend.
ensure_lavapipe() {
  lavapipe_present || apt_install "$1" mesa-vulkan-drivers || exit 1
}
