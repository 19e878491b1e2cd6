#!/usr/bin/env bash
# Fuzzing of every parser and loader with cargo-fuzz (libFuzzer), from seeds made from the
# fixtures, with a dictionary for the text formats, an RSS limit (blow-ups count as findings) and
# a per-input timeout (hangs count too). Prints each target's executions and coverage at the end.
#
#   bash scripts/fuzz.sh                      # every target, 600 s each, two at a time
#   FUZZ_SECONDS=60 FUZZ_TARGETS="obj gltf" bash scripts/fuzz.sh
# Installs the nightly toolchain and cargo-fuzz when missing. Findings land in fuzz/artifacts/;
# add each to tests/fixtures/hostile/ (with its expected error) so the stable test suite replays it.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${FUZZ_SECONDS:-600}
targets=${FUZZ_TARGETS:-"svdag_file octree obj gltf options materials ply stl_off"}
jobs=${FUZZ_PARALLEL:-2}
rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null 2>&1 || cargo +nightly install cargo-fuzz --locked

# Seeds from the fixtures: small files of every format (libFuzzer grows them from there).
cargo build -q -p svdag-viewer
svdag=target/debug/svdag
c=fuzz/corpus
mkdir -p $c/svdag_file $c/octree $c/obj $c/gltf $c/options $c/materials $c/ply $c/stl_off fuzz/logs
tetra=$c/obj/tetra.obj
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n' > "$tetra"
printf 'o a\nv 0 0 0\nv 2 0 0\nv 2 2 0\nv 0 2 0\nf -4 -3 -2 -1\no b\nv 0 0 1\nv 1 1 1\nv 0 1 1\nf 5/1/1 6/1/1 7/1/1\n' > $c/obj/quad.obj
# Parts of region builds (the smallest: regions are at least 2^7 a side).
$svdag build "$tetra" -d 8 -q --region 0/8 -o $c/svdag_file/tetra8-part.svdag
$svdag build assets/models/spot.obj -d 7 -q --region 0/1 -o $c/svdag_file/spot7-part.svdag
for d in 3 5; do
  $svdag build "$tetra" -d $d -q -o $c/svdag_file/tetra$d.svdag
  $svdag build "$tetra" -d $d -q --structure svo -o $c/svdag_file/tetra$d-svo.svdag
  $svdag build "$tetra" -d $d -q --structure tdag -o $c/svdag_file/tetra$d-tdag.svdag
  $svdag build assets/models/spot.obj -d $d -q -o $c/svdag_file/spot$d-colours.svdag
  $svdag build assets/models/spot.obj -d $d -q --normals -o $c/svdag_file/spot$d-normals.svdag
  $svdag build "$tetra" -d $d -q --normals --structure tdag -o $c/svdag_file/tetra$d-normals-tdag.svdag
  $svdag export "$tetra" -d $d -q -o "fuzz/logs/tetra$d"
  $svdag export assets/models/spot.obj -d $d -q --normals -o "fuzz/logs/spot$d-payload"
  for base in tetra$d spot$d-payload; do
    python3 - "fuzz/logs/$base" "$c/octree/$base.bin" <<'PY'
import struct, sys
base, out = sys.argv[1], sys.argv[2]
h, n, d = (open(base + ext, "rb").read() for ext in (".octree", ".octreenodes", ".octreedata"))
open(out, "wb").write(struct.pack("<HI", len(h), len(n)) + h + n + d)
PY
  done
done
cp tests/fixtures/gltf/tetra.gltf tests/fixtures/gltf/tetra.glb $c/gltf/
# PLY: a tetrahedron in each encoding, with a colour, an extra property and an extra element.
python3 - "$c/ply" <<'PY'
import struct, sys
v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
f = [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3, 0)]
for fmt, e in [("ascii", None), ("binary_little_endian", "<"), ("binary_big_endian", ">")]:
    head = (f"ply\nformat {fmt} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty short extra\nelement face 4\n"
            "property list uchar int vertex_indices\nelement edge 1\nproperty int a\nend_header\n").encode()
    if e is None:
        body = "".join(f"{x} {y} {z} 200 10 10 -3\n" for x, y, z in v) + "".join(f"{len(t)} " + " ".join(map(str, t)) + "\n" for t in f) + "7\n"
        body = body.encode()
    else:
        body = b"".join(struct.pack(e + "fffBBBh", *p, 200, 10, 10, -3) for p in v)
        body += b"".join(struct.pack(e + "B" + "i" * len(t), len(t), *t) for t in f) + struct.pack(e + "i", 7)
    open(f"{sys.argv[1]}/tetra-{fmt}.ply", "wb").write(head + body)
PY
# STL (first byte even) in both encodings and OFF (odd), a tetrahedron and a quad.
python3 - "$c/stl_off" <<'PY'
import struct, sys
v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
f = [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
binary = b"solid".ljust(80, b" ") + struct.pack("<I", len(f))
binary += b"".join(struct.pack("<12fH", 0, 0, 1, *v[a], *v[b], *v[c], 0) for a, b, c in f)
ascii = "solid t\n" + "".join("facet normal 0 0 1\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in (v[i] for i in t)) + "endloop\nendfacet\n" for t in f) + "endsolid t\n"
off = "OFF\n# t\n4 5 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in v) + "".join(f"3 {a} {b} {c}\n" for a, b, c in f) + "4 0 1 2 3 255 0 0\n"
open(f"{sys.argv[1]}/tetra-binary.stl", "wb").write(b"\0" + binary)
open(f"{sys.argv[1]}/tetra-ascii.stl", "wb").write(b"\0" + ascii.encode())
open(f"{sys.argv[1]}/tetra.off", "wb").write(b"\1" + off.encode())
PY
# Materials: an MTL library (first byte even) and small PNGs of several colour types (odd).
{ printf '\0'; cat assets/models/spot.mtl; printf 'newmtl b\nKd 0.1 0.2 0.3\nmap_Kd -s 1 1 1 t.png\n'; } > $c/materials/spot.mtl
python3 - "$c/materials" <<'PY'
import struct, sys, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
for ct, ch, depth in [(0, 1, 8), (2, 3, 8), (4, 2, 8), (6, 4, 8), (6, 4, 16), (3, 1, 8), (0, 1, 1)]:
    w = h = 3
    row = bytes(range(w * ch * depth // 8 or 1))
    raw = b"".join(b"\0" + row for _ in range(h))
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ct, 0, 0, 0))
    if ct == 3:
        png += chunk(b"PLTE", bytes(range(9)))
    png += chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    open(f"{sys.argv[1]}/t{ct}-{depth}.png", "wb").write(b"\x01" + png)
PY
# JPEGs (odd too): baseline, progressive, grey, CMYK, 4:2:0 — the texture fixtures.
for f in tests/fixtures/textures/*.jpg; do { printf '\1'; cat "$f"; } > "$c/materials/$(basename "$f")"; done
for s in "1.8,1.4,2.0,0.5,0.5,0.5,0,1,0,45" "0,0,-3,0.5,0.5,0.5,0,1,0,90" "+z" "-y" "shaded" "ao" "hash" "lossy" "-1,-1,-1,1,1,1" "0,0,0,1e38,2,3"; do
  printf '%s' "$s" > "$c/options/$(printf '%s' "$s" | md5sum | cut -c1-8)"
done
# Statistics JSON as `svdag stats --json` writes it (Stats::from_json), with colours and normals.
cp fuzz/seeds/stats.json "$c/options/stats-json"

dict() { case $1 in obj) echo "-dict=fuzz/dict/obj.dict";; gltf) echo "-dict=fuzz/dict/gltf.dict";; octree) echo "-dict=fuzz/dict/octree.dict";; ply) echo "-dict=fuzz/dict/ply.dict";; stl_off) echo "-dict=fuzz/dict/stl_off.dict";; esac; }
run() {
  local t=$1
  cargo +nightly fuzz run "$t" --fuzz-dir fuzz "$c/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 -timeout=20 \
    -max_len=65536 -print_final_stats=1 $(dict "$t") > "fuzz/logs/$t.log" 2>&1
  echo "$t: exit $?"
}
cargo +nightly fuzz build --fuzz-dir fuzz
running=0
for t in $targets; do
  run "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
done
wait
echo
echo "| target | executions | coverage (edges) | features | corpus | findings |"
echo "|---|---|---|---|---|---|"
for t in $targets; do
  log=fuzz/logs/$t.log
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(echo "$last" | sed -n 's/.* cov: \([0-9]*\).*/\1/p')
  ft=$(echo "$last" | sed -n 's/.* ft: \([0-9]*\).*/\1/p')
  corp=$(echo "$last" | sed -n 's/.* corp: \([0-9]*\/[0-9a-zA-Z]*\).*/\1/p')
  found=$(ls fuzz/artifacts/$t 2>/dev/null | wc -l)
  echo "| $t | ${execs:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | $found |"
done
