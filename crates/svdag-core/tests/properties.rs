//! Property tests on random voxel sets: the DAG is lossless, minimal and the same from both reducers.

use proptest::prelude::*;
use svdag_core::{Depth, Reducer, StructureKind, Svo, VoxelSet, WordBuffer, morton_decode, morton_encode};

/// Random voxel sets with structure worth merging: clusters of nearby voxels plus repeated
/// copies of one random pattern at random places, so that real merges happen.
fn voxel_sets() -> impl Strategy<Value = VoxelSet> {
    (
        2u32..=7,
        prop::collection::vec(any::<u64>(), 0..400),
        prop::collection::vec((0u32..4, 0u32..4, 0u32..4), 1..20),
        0usize..30,
    )
        .prop_map(|(d, seeds, pattern, copies)| {
            let depth = Depth::new(d).unwrap();
            let cells = depth.cell_count();
            let mut codes: Vec<u64> = seeds.iter().map(|s| s % cells).collect();
            let g = depth.grid() as u32;
            for c in 0..copies {
                let off = (seeds.get(c).copied().unwrap_or(c as u64) % u64::from(g.max(4) / 4)) as u32 * 4;
                for &(x, y, z) in &pattern {
                    let (x, y, z) = ((x + off) % g, (y + 2 * off) % g, (z + off / 2) % g);
                    codes.push(morton_encode(x, y, z));
                }
            }
            VoxelSet::from_unsorted(depth, codes).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn dag_is_lossless_minimal_and_reducer_independent(voxels in voxel_sets()) {
        let svo = Svo::build(&voxels);
        let hash = svo.reduce(Reducer::Hash);
        let sort = svo.reduce(Reducer::Sort);
        let hash_words = WordBuffer::from_dag(&hash).unwrap();
        let sort_words = WordBuffer::from_dag(&sort).unwrap();
        // Sort reducer == hash reducer, byte for byte.
        prop_assert_eq!(&hash_words, &sort_words);
        // expand(reduce(s)) == s, and the same for the SVO.
        prop_assert_eq!(hash_words.expand(), voxels.clone());
        let svo_words = WordBuffer::from_svo(&svo).unwrap();
        prop_assert_eq!(svo_words.expand(), voxels.clone());
        // The DAG is minimal: validate() rejects two equal nodes in a level; and no two
        // nodes of a level are equal as decoded content either.
        prop_assert!(hash_words.validate().is_ok());
        prop_assert!(svo_words.validate().is_ok());
        let levels = hash.levels();
        for l in 0..levels.depth().brick_level() {
            let level = levels.interior(l);
            let mut seen = std::collections::HashSet::new();
            for i in 0..level.len() {
                let id = svdag_core::NodeId(i as u32);
                prop_assert!(seen.insert((level.mask(id), level.children(id).to_vec())), "level {} holds a duplicate", l);
            }
        }
        let mut bricks = std::collections::HashSet::new();
        for b in levels.bricks() {
            prop_assert!(bricks.insert(*b), "duplicate brick");
        }
        // Reducing the DAG again changes nothing, and decoding gives it back.
        let again = WordBuffer::from_dag(&svdag_core::Dag::reduce_levels(levels, Reducer::Sort)).unwrap();
        prop_assert_eq!(&again, &hash_words);
        let decoded = WordBuffer::from_words(voxels.depth(), StructureKind::Dag, hash_words.words().to_vec()).unwrap();
        prop_assert_eq!(WordBuffer::from_dag(&decoded.decode_dag().unwrap()).unwrap(), hash_words);
    }

    #[test]
    fn tdag_is_lossless_and_queries_agree(voxels in voxel_sets()) {
        let dag = Svo::build(&voxels).reduce(Reducer::Hash);
        let tdag = svdag_core::Tdag::from_dag(&dag);
        let words = WordBuffer::from_tdag(&tdag).unwrap();
        prop_assert_eq!(words.kind(), StructureKind::Tdag);
        prop_assert!(words.validate().is_ok());
        prop_assert_eq!(words.bytes(), tdag.bytes());
        prop_assert_eq!(words.expand(), voxels.clone());
        prop_assert!(words.voxels().eq(voxels.codes().iter().copied()));
        prop_assert_eq!(words.voxel_count(), voxels.len() as u64);
        let dag_words = WordBuffer::from_dag(&dag).unwrap();
        // Never larger than the DAG but for the level descriptors.
        let directory = svdag_core::TDAG_DIRECTORY_WORDS + svdag_core::TDAG_LEVEL_WORDS * voxels.depth().brick_level();
        prop_assert!(words.bytes() <= dag_words.bytes() + 4 * u64::from(directory), "never larger than the DAG");
        let g = voxels.depth().grid();
        for k in 0..64u64 {
            let code = (k * 2_654_435_761) % voxels.depth().cell_count();
            let p = morton_decode(code);
            prop_assert_eq!(words.contains(p), dag_words.contains(p), "voxel {:?} of {}", p, g);
        }
        for &code in voxels.codes().iter().take(64) {
            prop_assert!(words.contains(morton_decode(code)));
        }
        // Canonical: the same voxels give the same words; the words survive a round trip.
        let again = WordBuffer::from_tdag(&svdag_core::Tdag::from_dag(&Svo::build(&words.expand()).reduce(Reducer::Sort))).unwrap();
        prop_assert_eq!(&again, &words);
        let copy = WordBuffer::from_words(voxels.depth(), StructureKind::Tdag, words.words().to_vec()).unwrap();
        prop_assert_eq!(copy, words);
    }

    #[test]
    fn dag_of_set_equals_dag_of_its_expansion(voxels in voxel_sets()) {
        // Canonical: the same voxel set gives the same bytes every time.
        let a = WordBuffer::from_dag(&Svo::build(&voxels).reduce(Reducer::Hash)).unwrap();
        let b = WordBuffer::from_dag(&Svo::build(&a.expand()).reduce(Reducer::Hash)).unwrap();
        prop_assert_eq!(a, b);
    }
}

#[test]
fn merges_really_happen_on_repeated_patterns() {
    // A 4³ block of voxels repeated at 8 places: the DAG stores one brick.
    let depth = Depth::new(5).unwrap();
    let mut codes = Vec::new();
    for k in 0..8u32 {
        let (ox, oy, oz) = ((k & 1) * 16, (k >> 1 & 1) * 16, (k >> 2) * 16);
        codes.push(morton_encode(ox + 1, oy + 2, oz + 3));
        codes.push(morton_encode(ox + 2, oy + 2, oz + 3));
    }
    let voxels = VoxelSet::from_unsorted(depth, codes).unwrap();
    let dag = Svo::build(&voxels).reduce(Reducer::Hash);
    assert_eq!(dag.levels().bricks().len(), 1);
    assert_eq!(dag.levels().level_len(1), 1, "all 8 level-1 subtrees are equal");
}
