//! Stanford PLY input (issue 12): the three encodings give the same mesh as the OBJ they were
//! written from, polygons are fanned, unknown elements and properties are read past, vertex
//! colours are kept, and every lie a header can tell is a typed error.

mod common;

use common::{bunny_mesh as bunny, loads_as};
use svdag_core::{Depth, Error, GridFrame, MemoryBudget, Mesh, MeshProblem, NoProgress};

/// `mesh` as PLY in `format`, with an extra vertex property, an extra list per face and an
/// extra element, which a reader must read past.
fn write_ply(mesh: &Mesh, format: &str) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat {format} 1.0\ncomment written by the test\nelement vertex {}\nproperty float x\nproperty double y\n\
         property float z\nproperty uchar confidence\nelement face {}\nproperty list uchar int vertex_indices\n\
         property list ushort float texcoord\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    )
    .into_bytes();
    let big = format == "binary_big_endian";
    let put = |out: &mut Vec<u8>, b: &[u8]| {
        if big {
            out.extend(b.iter().rev());
        } else {
            out.extend_from_slice(b);
        }
    };
    for p in &mesh.positions {
        if format == "ascii" {
            out.extend(format!("{} {} {} 7\n", p[0], f64::from(p[1]), p[2]).bytes());
        } else {
            put(&mut out, &p[0].to_le_bytes());
            put(&mut out, &f64::from(p[1]).to_le_bytes());
            put(&mut out, &p[2].to_le_bytes());
            out.push(7);
        }
    }
    for t in &mesh.triangles {
        if format == "ascii" {
            out.extend(format!("3 {} {} {} 2 0.5 0.25\n", t[0], t[1], t[2]).bytes());
        } else {
            out.push(3);
            for &i in t {
                put(&mut out, &(i as i32).to_le_bytes());
            }
            put(&mut out, &2u16.to_le_bytes());
            put(&mut out, &0.5f32.to_le_bytes());
            put(&mut out, &0.25f32.to_le_bytes());
        }
    }
    if format == "ascii" {
        out.extend(b"0 1\n");
    } else {
        put(&mut out, &0i32.to_le_bytes());
        put(&mut out, &1i32.to_le_bytes());
    }
    out
}

#[test]
fn every_encoding_reads_the_mesh_it_was_written_from() {
    let mesh = bunny();
    let dir = tempfile::tempdir().unwrap();
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let got = loads_as(&mesh, dir.path(), &format!("bunny-{format}.PLY"), &write_ply(&mesh, format));
        assert_eq!(got.triangles, mesh.triangles, "{format}");
        assert_eq!(got.positions, mesh.positions, "{format}: positions exactly (f32 printed round-trips)");
        assert!(got.appearance.is_none(), "no colours in the file");
    }
    // The pipeline takes it as a mesh.
    let path = common::write(dir.path(), "bunny.ply", write_ply(&mesh, "binary_little_endian"));
    let depth = Depth::new(7).unwrap();
    let want = svdag_core::voxelize(&mesh, &GridFrame::enclosing(&mesh.bounds()), depth, &NoProgress).unwrap();
    let options = svdag_core::BuildOptions { depth: Some(depth), ..Default::default() };
    let model = svdag_core::build(&path, &options, &NoProgress).unwrap();
    assert_eq!(model.stats().voxels, want.len() as u64);
}

#[test]
fn polygons_are_fanned_and_vertex_colours_kept() {
    let ply = b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n\
        property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n\
        property list uchar uint vertex_index\nend_header\n\
        0 0 0 255 0 0\n1 0 0 255 0 0\n1 1 0 255 0 0\n0.5 1.5 0 255 0 0\n0 1 0 255 0 0\n5 0 1 2 3 4\n";
    let mesh = Mesh::load_ply_from("pentagon.ply", ply, &MemoryBudget::UNLIMITED).unwrap();
    assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    let a = mesh.appearance.as_ref().expect("vertex colours");
    assert_eq!(a.colour(1, [0.2, 0.3, 0.5]), [255, 0, 0]);
    let (voxels, colours) = svdag_core::voxelize_coloured(
        &mesh,
        &GridFrame::enclosing(&mesh.bounds()),
        Depth::new(4).unwrap(),
        &NoProgress,
    )
    .unwrap();
    assert!(!voxels.is_empty() && colours.iter().all(|&c| c == [255, 0, 0]));
    // Geometry only: no colours.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.ply");
    std::fs::write(&path, ply).unwrap();
    assert!(Mesh::load_geometry(&path).unwrap().appearance.is_none());
}

fn problem(bytes: &[u8]) -> Error {
    Mesh::load_ply_from("bad.ply", bytes, &MemoryBudget::UNLIMITED).expect_err("refused")
}

#[test]
fn lies_in_the_header_are_typed_errors() {
    let head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let verts: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|v| v.to_le_bytes()).collect();
    let face = |n: u8, idx: [i32; 3]| {
        let mut f = vec![n];
        f.extend(idx.iter().flat_map(|i| i.to_le_bytes()));
        f
    };
    let good = [head.as_bytes(), &verts, &face(3, [0, 1, 2])].concat();
    assert_eq!(Mesh::load_ply_from("ok.ply", &good, &MemoryBudget::UNLIMITED).unwrap().triangles.len(), 1);
    let data = |e: Error| match e {
        Error::Mesh { problem: MeshProblem::PlyData { what, .. }, .. } => what,
        e => panic!("{e}"),
    };
    let header = |e: Error| match e {
        Error::Mesh { problem: MeshProblem::PlyHeader { what, .. }, .. } => what,
        e => panic!("{e}"),
    };
    // A vertex count the file cannot hold: refused before anything is allocated.
    let lie = [head.replace("vertex 3", "vertex 4000000000").as_bytes(), &verts, &face(3, [0, 1, 2])].concat();
    assert_eq!(data(problem(&lie)), "the file ends before the element's records");
    // A list longer than the file, an index past the vertices, a face of two corners.
    assert_eq!(
        data(problem(&[head.as_bytes(), &verts, &face(250, [0, 1, 2])].concat())),
        "a list longer than the rest of the file"
    );
    assert!(matches!(
        problem(&[head.as_bytes(), &verts, &face(3, [0, 1, 3])].concat()),
        Error::VertexIndexOutOfRange { index: 3, .. }
    ));
    assert!(matches!(
        problem(&[head.as_bytes(), &verts, &face(3, [0, -1, 2])].concat()),
        Error::VertexIndexOutOfRange { .. }
    ));
    let two =
        [head.as_bytes(), &verts, &[2u8], &0i32.to_le_bytes()[..], &1i32.to_le_bytes()[..], &[0u8; 4][..]].concat();
    assert_eq!(data(problem(&two)), "a face needs three vertices");
    // Cut short.
    assert!(matches!(problem(&good[..good.len() - 3]), Error::Mesh { problem: MeshProblem::PlyData { .. }, .. }));
    // Header problems.
    assert_eq!(header(problem(b"plx\n")), "the file does not start with ply");
    assert_eq!(header(problem(b"ply\nformat ascii 1.0\nelement vertex 1\n")), "the header has no end_header line");
    assert_eq!(
        header(problem(b"ply\nformat ebcdic 1.0\nend_header\n")),
        "an unknown format (ascii, binary_little_endian or binary_big_endian 1.0)"
    );
    assert_eq!(
        header(problem(b"ply\nformat ascii 1.0\nproperty float x\nend_header\n")),
        "a property before any element"
    );
    assert_eq!(
        header(problem(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n")),
        "an unknown property type"
    );
    assert_eq!(header(problem(b"ply\nelement vertex 0\nend_header\n")), "no format line before end_header");
    let long = [b"ply\nformat ascii 1.0\n".as_slice(), &b"comment x\n".repeat(8000)].concat();
    assert_eq!(header(problem(&long)), "the header is longer than 64 KiB");
    // No triangles at all, and non-finite positions: the mesh checks every format shares.
    assert!(matches!(
        problem(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n"),
        Error::EmptyMesh { .. }
    ));
    let nan = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        element face 1\nproperty list uchar int vertex_indices\nend_header\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert!(matches!(problem(nan), Error::NonFiniteVertex { .. }));
}

#[test]
fn the_triangle_limit_stops_a_growing_face_list() {
    // Polygons of 200 corners each, fanned, against a budget for a few thousand triangles.
    let n = 400;
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face {n}\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
    );
    for _ in 0..n {
        ply.push_str("200");
        for k in 0..200 {
            ply.push_str(&format!(" {}", k % 3));
        }
        ply.push('\n');
    }
    let budget = MemoryBudget::bytes(svdag_core::Limit::TRIANGLE_BYTES * 5000 * 100 / 90);
    let err = Mesh::load_ply_from("many.ply", ply.as_bytes(), &budget).expect_err("over the limit");
    assert!(matches!(err, Error::LimitExceeded { limit: svdag_core::Limit::Triangles, .. }), "{err}");
}
