//! STL (binary and ASCII) and OFF input (issue 12): the bunny written in each reads back as the
//! same mesh (STL: its corners merged back into shared vertices), and malformed files are typed
//! errors.

mod common;

use common::{bunny_mesh as bunny, loads_as};
use svdag_core::{Depth, Error, GridFrame, MemoryBudget, Mesh, MeshProblem, NoProgress, voxelize};

fn binary_stl(mesh: &Mesh) -> Vec<u8> {
    let mut out = b"solid but binary: the header may say so".to_vec();
    out.resize(80, b' ');
    out.extend((mesh.triangles.len() as u32).to_le_bytes());
    for t in &mesh.triangles {
        out.extend([0f32; 3].iter().flat_map(|c| c.to_le_bytes()));
        for &i in t {
            out.extend(mesh.positions[i as usize].iter().flat_map(|c| c.to_le_bytes()));
        }
        out.extend([0u8; 2]);
    }
    out
}

fn ascii_stl(mesh: &Mesh) -> String {
    let mut s = String::from("solid bunny\n");
    for t in &mesh.triangles {
        s.push_str("  facet normal 0 0 1\n    outer loop\n");
        for &i in t {
            let p = mesh.positions[i as usize];
            s.push_str(&format!("      vertex {} {} {}\n", p[0], p[1], p[2]));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s + "endsolid bunny\n"
}

fn off(mesh: &Mesh) -> String {
    let mut s = format!("OFF\n# the bunny\n{} {} 0\n", mesh.positions.len(), mesh.triangles.len());
    for p in &mesh.positions {
        s.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
    }
    for t in &mesh.triangles {
        s.push_str(&format!("3 {} {} {} 255 0 0\n", t[0], t[1], t[2]));
    }
    s
}

#[test]
fn every_format_reads_the_bunny_back() {
    let mesh = bunny();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in [
        ("bunny-binary.stl", binary_stl(&mesh)),
        ("bunny-ascii.STL", ascii_stl(&mesh).into_bytes()),
        ("bunny.off", off(&mesh).into_bytes()),
    ] {
        let got = loads_as(&mesh, dir.path(), name, &bytes);
        assert_eq!(got.triangles.len(), mesh.triangles.len(), "{name}");
        let corners = |m: &Mesh| -> Vec<[[f32; 3]; 3]> {
            m.triangles.iter().map(|t| t.map(|i| m.positions[i as usize])).collect()
        };
        assert_eq!(corners(&got), corners(&mesh), "{name}: the same corners, triangle by triangle");
        // Shared vertices survive: STL merges equal corners back, OFF keeps the list as it is.
        let distinct: std::collections::HashSet<[u32; 3]> =
            mesh.triangles.iter().flatten().map(|&i| mesh.positions[i as usize].map(f32::to_bits)).collect();
        let want_vertices = if name.ends_with(".off") { mesh.positions.len() } else { distinct.len() };
        assert_eq!(got.positions.len(), want_vertices, "{name}");
    }
}

fn problem(format: &str, bytes: &[u8]) -> Error {
    Mesh::load_simple_from(format, "bad", bytes, &MemoryBudget::UNLIMITED).expect_err("refused")
}

#[test]
fn malformed_files_are_typed_errors() {
    let stl = |e: Error| match e {
        Error::Mesh { problem: MeshProblem::Stl { what, .. }, .. } => what,
        e => panic!("{e}"),
    };
    let off_what = |e: Error| match e {
        Error::Mesh { problem: MeshProblem::Off { what, .. }, .. } => what,
        e => panic!("{e}"),
    };
    // A binary count the length does not match, and no `solid` either.
    let mut b = vec![0u8; 84 + 50];
    b[80..84].copy_from_slice(&2u32.to_le_bytes());
    b[0] = 0xff;
    assert_eq!(stl(problem("stl", &b)), "neither a binary STL (84 + 50 n bytes) nor text");
    assert_eq!(stl(problem("stl", b"hello")), "neither a binary STL (84 + 50 n bytes) nor ASCII starting with solid");
    assert_eq!(
        stl(problem("stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n")),
        "a vertex needs three numbers"
    );
    assert_eq!(
        stl(problem("stl", b"solid x\nfacet\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n")),
        "a facet needs three vertices"
    );
    assert_eq!(stl(problem("stl", b"solid x\nfacet\nvertex 0 0 0\n")), "the file ends inside the solid (no endsolid)");
    assert!(matches!(problem("stl", b"solid x\nendsolid x\n"), Error::EmptyMesh { .. }));
    // A binary file of zero triangles is an empty mesh; a quad facet is fanned.
    let mut empty = vec![0u8; 84];
    empty[0] = 0xff;
    assert!(matches!(problem("stl", &empty), Error::EmptyMesh { .. }));
    let quad = b"solid q\nfacet\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
    let m = Mesh::load_simple_from("stl", "q.stl", quad, &MemoryBudget::UNLIMITED).unwrap();
    assert_eq!((m.positions.len(), m.triangles.len()), (4, 2));
    // OFF.
    assert_eq!(off_what(problem("off", b"PLY\n")), "the file does not start with OFF");
    assert_eq!(off_what(problem("off", b"OFF\n3\n")), "the counts line needs the vertex and face counts");
    assert_eq!(
        off_what(problem("off", b"OFF 4000000000 1 0\n0 0 0\n")),
        "more vertices and faces than the file has lines"
    );
    assert_eq!(off_what(problem("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n")), "the file ends before its vertices");
    assert_eq!(off_what(problem("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n")), "a vertex needs three numbers");
    assert_eq!(off_what(problem("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n")), "a face needs three vertices");
    assert_eq!(
        off_what(problem("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n")),
        "a face has fewer indices than its count"
    );
    assert!(matches!(
        problem("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"),
        Error::VertexIndexOutOfRange { index: 9, .. }
    ));
    let m = Mesh::load_simple_from(
        "off",
        "c.off",
        b"COFF 3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n",
        &MemoryBudget::UNLIMITED,
    )
    .unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
}

/// Found by the `stl_off` fuzz target: finite positions whose extent passes `f32`'s range gave
/// an infinite grid and no voxels at all; the frame is now made in `f64` for them, and every
/// triangle sets a voxel again.
#[test]
fn extents_past_f32_still_voxelize() {
    let positions =
        vec![[0.0, -1.063_382_4e37, 0.0], [3.396_151_4e38, 3.396_151_4e38, 3.396_151_4e38], [4.5e-44, 1.0, 0.0]];
    let mesh = Mesh::from_parts("huge", positions, vec![[0, 1, 2]]).unwrap();
    let frame = GridFrame::enclosing(&mesh.bounds());
    assert!(frame.side.is_finite() && frame.origin.iter().all(|o| o.is_finite()), "{frame:?}");
    let voxels = voxelize(&mesh, &frame, Depth::new(4).unwrap(), &NoProgress).unwrap();
    assert!(!voxels.is_empty());
    // Ordinary meshes keep the frame they always had (f32 arithmetic).
    let b = bunny();
    let f = GridFrame::enclosing(&b.bounds());
    let len = [0, 1, 2].map(|k| b.bounds().max[k] - b.bounds().min[k]);
    assert_eq!(f.side, f64::from(len[0].max(len[1]).max(len[2])));
}
