//! Region builds and their merge: parts merged in any order give the single build's DAG word for
//! word (and its TDAG and colours); incomplete, duplicate and mismatched sets are refused by name.

use std::path::{Path, PathBuf};
use svdag_core::{BuildOptions, BuildPath, Depth, Error, NoProgress, Region, SvdagFile, SvdagFileProblem};
use svdag_core::{build, build_region, merge_parts};

const BUNNY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/models/bunny.obj");
const SPOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("svdag-region-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Builds every part of `count` into `dir`, returning their paths (in reverse order, so that
/// the merge has to sort them).
fn build_parts(input: &str, options: &BuildOptions, count: u64, dir: &Path) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = Region::all(count)
        .unwrap()
        .map(|region| {
            let path = dir.join(format!("part_{}_of_{count}.svdag", region.index()));
            let part = build_region(input, options, region, &NoProgress).unwrap();
            assert_eq!(part.region(), region);
            part.save(&path).unwrap();
            path
        })
        .collect();
    paths.reverse();
    paths
}

#[test]
fn bunny_2048_in_8_and_64_parts_merges_into_the_single_build() {
    let dir = scratch("bunny");
    let options = BuildOptions { depth: Some(Depth::new(11).unwrap()), ..Default::default() };
    let single = build(BUNNY, &BuildOptions { path: BuildPath::InMemory, ..options }, &NoProgress).unwrap();
    for count in [8, 64] {
        let paths = build_parts(BUNNY, &options, count, &dir);
        let merged = merge_parts(&paths, &options, &NoProgress).unwrap();
        assert_eq!(merged.dag(), single.dag(), "{count} parts");
        assert_eq!(merged.stats().voxels, single.stats().voxels);
        assert_eq!(merged.tdag_buffer().unwrap(), single.tdag_buffer().unwrap(), "{count} parts: TDAG");
        assert_eq!(merged.frame(), single.frame());
        // Parts are deterministic: a rebuilt part is the same file, byte for byte.
        let again = dir.join("again.svdag");
        let region = Region::new(count / 2 + 1, count).unwrap();
        build_region(BUNNY, &options, region, &NoProgress).unwrap().save(&again).unwrap();
        let original = dir.join(format!("part_{}_of_{count}.svdag", region.index()));
        assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&original).unwrap());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn coloured_parts_merge_into_the_single_builds_colours() {
    let dir = scratch("spot");
    let options = BuildOptions { depth: Some(Depth::new(8).unwrap()), ..Default::default() };
    let single = build(SPOT, &options, &NoProgress).unwrap();
    assert!(single.colours().is_some());
    let paths = build_parts(SPOT, &options, 8, &dir);
    let merged = merge_parts(&paths, &options, &NoProgress).unwrap();
    assert_eq!(merged.dag(), single.dag());
    assert_eq!(merged.colours(), single.colours());
    let lossy = BuildOptions { colours: "lossy".parse().unwrap(), ..options };
    let single_lossy = build(SPOT, &lossy, &NoProgress).unwrap();
    let merged_lossy = merge_parts(&paths, &lossy, &NoProgress).unwrap();
    assert_eq!(merged_lossy.colours(), single_lossy.colours());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn incomplete_duplicate_and_mismatched_parts_are_refused_by_name() {
    let dir = scratch("refused");
    let options = BuildOptions { depth: Some(Depth::new(8).unwrap()), ..Default::default() };
    let mut paths = build_parts(BUNNY, &options, 8, &dir);
    paths.sort();
    // Missing: regions 3 and 5.
    let some: Vec<&PathBuf> =
        paths.iter().filter(|p| !p.ends_with("part_3_of_8.svdag") && !p.ends_with("part_5_of_8.svdag")).collect();
    match merge_parts(&some, &options, &NoProgress) {
        Err(Error::MissingParts { count: 8, missing, more: 0 }) => assert_eq!(missing, vec![3, 5]),
        other => panic!("missing parts: {other:?}"),
    }
    assert!(matches!(merge_parts(&[] as &[PathBuf], &options, &NoProgress), Err(Error::MissingParts { count: 0, .. })));
    // Duplicate: region 2 twice (a copy under another name).
    let copy = dir.join("copy_of_2.svdag");
    std::fs::copy(dir.join("part_2_of_8.svdag"), &copy).unwrap();
    let mut with_copy = paths.clone();
    with_copy.push(copy.clone());
    match merge_parts(&with_copy, &options, &NoProgress) {
        Err(e @ Error::DuplicatePart { .. }) => {
            assert!(e.to_string().contains("part_2_of_8.svdag") && e.to_string().contains("copy_of_2.svdag"), "{e}")
        }
        other => panic!("duplicate: {other:?}"),
    }
    // Mismatched: a part of another depth, of another count, of another input.
    let other_depth = dir.join("other_depth.svdag");
    let d9 = BuildOptions { depth: Some(Depth::new(9).unwrap()), ..options };
    build_region(BUNNY, &d9, Region::new(0, 8).unwrap(), &NoProgress).unwrap().save(&other_depth).unwrap();
    let other_count = dir.join("other_count.svdag");
    build_region(BUNNY, &options, Region::new(0, 1).unwrap(), &NoProgress).unwrap().save(&other_count).unwrap();
    let other_input = dir.join("other_input.svdag");
    build_region(
        SPOT,
        &BuildOptions { colours: "none".parse().unwrap(), ..options },
        Region::new(0, 8).unwrap(),
        &NoProgress,
    )
    .unwrap()
    .save(&other_input)
    .unwrap();
    for (odd, what) in [(&other_depth, "depth"), (&other_count, "region count"), (&other_input, "")] {
        let mut set = paths[1..].to_vec();
        set.push(odd.clone());
        match merge_parts(&set, &BuildOptions { depth: None, ..options }, &NoProgress) {
            Err(e @ Error::PartMismatch { .. }) => {
                let text = e.to_string();
                assert!(text.contains(&*odd.file_name().unwrap().to_string_lossy()) && text.contains(what), "{text}")
            }
            other => panic!("{}: {other:?}", odd.display()),
        }
    }
    // A part is not a model, and a model is not a part.
    match SvdagFile::load(&paths[0]) {
        Err(Error::SvdagFile { problem: SvdagFileProblem::IsPart, .. }) => {}
        other => panic!("a part loaded as a model: {other:?}"),
    }
    let model = dir.join("model.svdag");
    let built = build(BUNNY, &options, &NoProgress).unwrap();
    SvdagFile::new(built.frame(), built.dag().clone()).save(&model).unwrap();
    let mut set = paths[1..].to_vec();
    set.push(model);
    assert!(matches!(
        merge_parts(&set, &options, &NoProgress),
        Err(Error::SvdagFile { problem: SvdagFileProblem::NotPart, .. })
    ));
    // A part that says it is one of 8^14 regions: the error lists the first missing ones at once
    // (no walk over all 8^14 indices).
    let mut bytes = std::fs::read(&paths[0]).unwrap();
    let section = bytes.len() - 4 * (6 + 6 + 1);
    let data = section + 4 * 6;
    bytes[data..data + 4].copy_from_slice(&21u32.to_le_bytes());
    bytes[data + 4..data + 8].copy_from_slice(&14u32.to_le_bytes());
    let crc = crc32fast::hash(&bytes[section..bytes.len() - 4]);
    let end = bytes.len();
    bytes[end - 4..].copy_from_slice(&crc.to_le_bytes());
    let one_of_many = dir.join("one_of_8_to_the_14.svdag");
    std::fs::write(&one_of_many, &bytes).unwrap();
    match merge_parts(&[&one_of_many], &BuildOptions { depth: None, ..options }, &NoProgress) {
        Err(Error::MissingParts { count, missing, more }) => {
            assert_eq!(count, 1 << 42);
            assert_eq!(missing, (1..17).collect::<Vec<u64>>());
            assert_eq!(more as u64, (1 << 42) - 17);
        }
        other => panic!("one of 8^14: {other:?}"),
    }
    // Regions too small for the depth, and regions that are not.
    assert!(matches!(
        build_region(BUNNY, &options, Region::new(0, 64).unwrap(), &NoProgress),
        Err(Error::BadRegion { .. })
    ));
    for bad in ["3/10", "8/8", "x/8", "3", "-1/8"] {
        assert!(matches!(bad.parse::<Region>(), Err(Error::BadRegion { .. })), "{bad}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
