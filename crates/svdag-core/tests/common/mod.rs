//! Builders of small input files for the input tests (shared by several test files).
#![allow(dead_code, missing_docs)]

use std::path::{Path, PathBuf};

pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Standard base64 with padding (for glTF data URIs).
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = u32::from(c[0]) << 16 | u32::from(*c.get(1).unwrap_or(&0)) << 8 | u32::from(*c.get(2).unwrap_or(&0));
        for i in 0..4 {
            if i <= c.len() {
                out.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A tetrahedron as glTF buffer bytes: 4 positions (48 bytes) then 12 u16 indices (24 bytes).
pub fn tetra_bin() -> Vec<u8> {
    let p: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let idx: [u16; 12] = [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3];
    let mut b = Vec::new();
    for v in p {
        for c in v {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in idx {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

/// glTF JSON for the tetrahedron: a parent node scaled by 2 and a child translated by +10 x, the
/// mesh on the child, so the world bounds are [20, 22] × [0, 2] × [0, 2].
pub fn tetra_json(buffer_uri: Option<&str>) -> String {
    let uri = buffer_uri.map(|u| format!(r#","uri":"{u}""#)).unwrap_or_default();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"scale":[2,2,2],"children":[1]}},{{"translation":[10,0,0],"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
"buffers":[{{"byteLength":72{uri}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":24}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}},
{{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}}]}}"#
    )
}

/// A binary glTF container of the tetrahedron.
pub fn tetra_glb() -> Vec<u8> {
    let mut json = tetra_json(None).into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = tetra_bin();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    out.extend_from_slice(&bin);
    out
}

pub fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write fixture");
    p
}

/// Files in `dir` (to check that nothing was left behind).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The bundled Stanford bunny (`tests/fixtures/models/bunny.obj`).
pub fn bunny_mesh() -> svdag_core::Mesh {
    svdag_core::Mesh::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/models/bunny.obj"))
        .expect("the bundled bunny")
}

/// Writes `bytes` as `dir/name`, loads it back as a mesh (by its extension) and checks that it
/// voxelizes, at depth 7 in `mesh`'s grid, exactly as `mesh` does; returns what was loaded.
pub fn loads_as(mesh: &svdag_core::Mesh, dir: &Path, name: &str, bytes: &[u8]) -> svdag_core::Mesh {
    use svdag_core::{Depth, GridFrame, NoProgress, voxelize};
    let path = write(dir, name, bytes);
    let got = svdag_core::Mesh::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (frame, depth) = (GridFrame::enclosing(&mesh.bounds()), Depth::new(7).unwrap());
    let want = voxelize(mesh, &frame, depth, &NoProgress).unwrap();
    assert_eq!(voxelize(&got, &frame, depth, &NoProgress).unwrap(), want, "{name}: the same voxels");
    got
}
