//! The text parsers of cameras, options (regions `i/N` among them) and statistics JSON; a camera that parses renders a small
//! frame with no NaN-driven surprise, and statistics that parse read back as they are written.
#![no_main]

use libfuzzer_sys::fuzz_target;
use svdag_core::{AxisDir, Camera, ColourMode, Depth, Reducer, ShadeMode, View, VoxelSet, WordBuffer};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = text.parse::<ShadeMode>();
    let _ = text.parse::<Reducer>();
    let _ = text.parse::<AxisDir>();
    let _ = text.parse::<ColourMode>();
    if let Ok(b) = text.parse::<svdag_core::Bounds>() {
        assert!((0..3).all(|k| b.min[k] <= b.max[k]), "a parsed box is ordered");
    }
    if let Ok(region) = text.parse::<svdag_core::Region>() {
        assert!(region.index() < region.count(), "a parsed region is below its count");
        assert_eq!(region.to_string().parse::<svdag_core::Region>().ok(), Some(region), "regions read back as written");
    }
    if let Ok(stats) = svdag_core::Stats::from_json(text) {
        assert_eq!(svdag_core::Stats::from_json(&stats.to_json()).ok(), Some(stats), "stats read back as written");
    }
    if let Ok(camera) = Camera::parse_perspective(text) {
        let voxels = VoxelSet::from_unsorted(Depth::new(3).expect("depth"), vec![0, 9, 300, 511]).expect("voxels");
        let dag = WordBuffer::from_dag(&svdag_core::Svo::build(&voxels).reduce(Reducer::Hash)).expect("encodes");
        for mode in ShadeMode::ALL {
            let frame = svdag_core::render(&dag, &View::new(camera, 4, 3, mode));
            assert_eq!(frame.rgba.len(), 4 * 3 * 4);
        }
    }
});
