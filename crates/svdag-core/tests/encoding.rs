//! The structural check of word buffers: each way of breaking the brick encoding is caught.

use svdag_core::{Depth, EncodingError, Reducer, StructureKind, Svo, VoxelSet, WordBuffer, morton_encode};

fn sample() -> (VoxelSet, WordBuffer, WordBuffer) {
    // Depth 4: two equal 2-voxel bricks in root octants 0 and 7, and a 1-voxel brick in octant 7.
    let depth = Depth::new(4).unwrap();
    let codes = vec![
        morton_encode(0, 0, 0),
        morton_encode(1, 0, 0),
        morton_encode(8, 8, 8),
        morton_encode(9, 8, 8),
        morton_encode(15, 15, 15),
    ];
    let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
    let svo = Svo::build(&voxels);
    let s = WordBuffer::from_svo(&svo).unwrap();
    let d = WordBuffer::from_dag(&svo.reduce(Reducer::Hash)).unwrap();
    (voxels, s, d)
}

fn check(depth: u32, kind: StructureKind, words: Vec<u32>) -> Result<WordBuffer, EncodingError> {
    WordBuffer::from_words(Depth::new(depth).unwrap(), kind, words)
}

#[test]
fn layout_is_as_documented() {
    let (voxels, svo, dag) = sample();
    // Root: children in slots 0 and 7; level 1: two nodes with 1 and 2 bricks; level 2: bricks.
    assert_eq!(svo.words()[0], 0b1000_0001);
    assert_eq!(svo.words()[1], 3, "first child right after the root's 3 words");
    assert_eq!(svo.expand(), voxels);
    assert_eq!(dag.expand(), voxels);
    // The two equal bricks are one in the DAG.
    assert_eq!(svo.words().len(), 3 + (2 + 3) + 3 * 2);
    assert_eq!(dag.words().len(), 3 + (2 + 3) + 2 * 2);
}

#[test]
fn every_breakage_is_reported() {
    let (_, svo, dag) = sample();
    let s = svo.words().to_vec();
    let d = dag.words().to_vec();
    let mut w = s.clone();
    w[0] |= 1 << 9;
    assert!(matches!(check(4, StructureKind::Svo, w), Err(EncodingError::ReservedBits { node: 0, .. })));
    let mut w = s.clone();
    w[1] = 1000;
    assert!(matches!(check(4, StructureKind::Svo, w), Err(EncodingError::BadLayout { .. })));
    let mut w = s.clone();
    w[1] = 0;
    assert!(
        matches!(check(4, StructureKind::Svo, w), Err(EncodingError::BadLayout { level: 1, .. })),
        "a pointer back to the root"
    );
    let mut w = s.clone();
    w.push(0);
    assert!(matches!(check(4, StructureKind::Svo, w), Err(EncodingError::TrailingWords { extra: 1 })));
    let w = s[..s.len() - 1].to_vec();
    assert!(matches!(check(4, StructureKind::Svo, w), Err(EncodingError::Truncated { .. })));
    let mut w = s.clone();
    let n = w.len();
    w[n - 2] = 0;
    w[n - 1] = 0;
    assert!(matches!(check(4, StructureKind::Svo, w), Err(EncodingError::EmptyNode { level: 2, .. })));
    // A DAG whose two level-1 pointers share a brick is a valid DAG but not a valid SVO.
    assert!(matches!(check(4, StructureKind::Svo, d.clone()), Err(EncodingError::SharedSvoNode { level: 2, .. })));
    // An SVO with equal bricks is valid as an SVO, but as a DAG it is not minimal.
    assert!(matches!(check(4, StructureKind::Dag, s.clone()), Err(EncodingError::DuplicateDagNode { level: 2, .. })));
    assert!(check(4, StructureKind::Svo, s).is_ok());
    assert!(check(4, StructureKind::Dag, d).is_ok());
    // An empty root is the one empty node allowed.
    let empty = WordBuffer::from_svo(&Svo::build(&VoxelSet::empty(Depth::new(5).unwrap()))).unwrap();
    assert_eq!(empty.words(), &[0]);
    assert!(empty.expand().is_empty());
    assert!(check(2, StructureKind::Dag, vec![0, 0]).is_ok());
    assert!(matches!(check(2, StructureKind::Dag, vec![]), Err(EncodingError::Truncated { .. })));
}
