//! Progress as a `Progress` sees it: one stage at a time, each announced total met exactly by
//! its steps, and the voxels' attributes — computed beside the SVO in a build — shown as their
//! own stage, with every one of their steps, after the structures' stages when they outlast them
//! (on one thread, where they run first, before them).

use std::sync::Mutex;
use svdag_core::{
    Appearance, BuildOptions, BuildPath, ColourMode, Depth, GridFrame, Material, Mesh, Progress, Stage, build_mesh,
    voxelize_coloured,
};

const SPOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/models/spot.obj");

#[derive(Clone, Copy, Debug, PartialEq)]
enum Event {
    Begin(Stage, u64),
    Advance(u64),
    Finish(Stage),
}

/// Records every call.
#[derive(Default)]
struct Recorder(Mutex<Vec<Event>>);

impl Progress for Recorder {
    fn begin(&self, stage: Stage, total: u64) {
        self.0.lock().unwrap().push(Event::Begin(stage, total));
    }
    fn advance(&self, units: u64) {
        self.0.lock().unwrap().push(Event::Advance(units));
    }
    fn finish(&self, stage: Stage) {
        self.0.lock().unwrap().push(Event::Finish(stage));
    }
}

impl Recorder {
    /// The stages in the order they ran, each with its announced total and its steps, after
    /// checking that stages do not overlap and that steps come only inside one.
    fn stages(&self) -> Vec<(Stage, u64, u64)> {
        let mut stages = Vec::new();
        let mut open: Option<(Stage, u64, u64)> = None;
        for &event in self.0.lock().unwrap().iter() {
            match event {
                Event::Begin(stage, total) => {
                    assert!(open.is_none(), "{stage:?} begun inside {open:?}");
                    open = Some((stage, total, 0));
                }
                Event::Advance(units) => open.as_mut().expect("a step inside a stage").2 += units,
                Event::Finish(stage) => {
                    let done = open.take().expect("a stage to finish");
                    assert_eq!(done.0, stage, "finished another stage than the one begun");
                    stages.push(done);
                }
            }
        }
        assert!(open.is_none(), "{open:?} never finished");
        stages
    }
}

/// Each stage took exactly the steps it announced (none for a stage of unknown length).
fn assert_totals_met(stages: &[(Stage, u64, u64)]) {
    for &(stage, total, steps) in stages {
        assert_eq!(steps, total, "{stage:?}: steps against its total");
    }
}

fn names(stages: &[(Stage, u64, u64)]) -> Vec<&'static str> {
    stages.iter().map(|s| s.0.name()).collect()
}

#[test]
fn coloured_voxelization_counts_its_attributes_as_a_stage() {
    let spot = Mesh::load(SPOT).unwrap();
    let recorder = Recorder::default();
    let (voxels, colours) =
        voxelize_coloured(&spot, &GridFrame::enclosing(&spot.bounds()), Depth::new(8).unwrap(), &recorder).unwrap();
    assert_eq!(voxels.len(), colours.len());
    let stages = recorder.stages();
    assert_eq!(names(&stages), ["voxelize", "attributes"]);
    // One step a sub-cube in each pass.
    assert!(stages[0].1 > 0);
    assert_eq!(stages[1].1, stages[0].1);
    assert_totals_met(&stages);
    // Without colours, no attributes' stage.
    let recorder = Recorder::default();
    svdag_core::voxelize(&spot, &GridFrame::enclosing(&spot.bounds()), Depth::new(8).unwrap(), &recorder).unwrap();
    assert_eq!(names(&recorder.stages()), ["voxelize"]);
}

/// A mesh whose voxels' colours are slow to find beside its structures: many crossing
/// triangles, each its own colour, through a small grid, so that nearly every voxel is tested
/// against dozens of triangles while its SVO is a few thousand nodes.
fn crossing_fan(triangles: u32) -> Mesh {
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    for i in 0..triangles {
        let a = i as f32 * 0.618_034 * std::f32::consts::TAU;
        let b = i as f32 * 0.414_214 * std::f32::consts::TAU;
        let n = vertices.len() as u32;
        vertices.push([0.5 + 0.5 * a.cos(), 0.5 + 0.5 * a.sin(), 0.0]);
        vertices.push([0.5 - 0.5 * b.cos(), 0.5 - 0.5 * b.sin(), 1.0]);
        vertices.push([0.5 + 0.5 * b.sin(), 0.5 - 0.5 * a.cos(), 0.5 + 0.4 * (a + b).sin()]);
        faces.push([n, n + 1, n + 2]);
    }
    let mut mesh = Mesh::from_parts("fan", vertices, faces).unwrap();
    mesh.appearance = Some(Appearance {
        materials: (0..triangles)
            .map(|i| Material {
                base: [(i % 7) as f32 / 6.0, (i % 5) as f32 / 4.0, (i % 3) as f32 / 2.0, 1.0],
                texture: None,
            })
            .collect(),
        triangle_materials: (0..triangles).collect(),
        ..Default::default()
    });
    mesh
}

/// The fan of `triangles` built in memory with lossless colours at `depth` on a pool of
/// `threads`: the model and the stages the build's progress saw.
fn build_fan(threads: usize, depth: u32, triangles: u32) -> (svdag_core::Model, Vec<(Stage, u64, u64)>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let options = BuildOptions {
        depth: Some(Depth::new(depth).unwrap()),
        path: BuildPath::InMemory,
        colours: ColourMode::Lossless,
        ..Default::default()
    };
    let recorder = Recorder::default();
    let model = pool.install(|| build_mesh("fan", crossing_fan(triangles), &options, &recorder)).unwrap();
    assert!(model.colours().is_some());
    (model, recorder.stages())
}

#[test]
fn a_build_shows_its_attributes_after_its_structures_when_they_outlast_them() {
    // Enough threads that the structures' side runs at once beside the attributes'.
    let (model, stages) = build_fan(4, 7, 400);
    let t = &model.stats().timings_ms;
    let (attributes_ms, structures_ms) = (t.colours, t.build_svo + t.reduce + t.encode);
    assert_eq!(
        names(&stages),
        ["voxelize", "build_svo", "reduce", "encode", "attributes"],
        "attributes {attributes_ms:.1} ms beside structures {structures_ms:.1} ms"
    );
    // Shown late, with every sub-cube: those done before it was shown and those after.
    assert_eq!(stages[4].1, stages[0].1);
    assert_totals_met(&stages);
}

#[test]
fn on_one_thread_a_build_shows_its_attributes_first() {
    // The join runs the attributes to their end, then the structures (as in the browser).
    let (_, stages) = build_fan(1, 6, 50);
    assert_eq!(names(&stages), ["voxelize", "attributes", "build_svo", "reduce", "encode"]);
    assert_eq!(stages[1].1, stages[0].1);
    assert_totals_met(&stages);
}

#[test]
fn every_build_path_meets_its_stages_totals() {
    let spot = Mesh::load(SPOT).unwrap();
    for (path, colours) in [
        (BuildPath::InMemory, ColourMode::None),
        (BuildPath::InMemory, ColourMode::Lossless),
        (BuildPath::Streaming, ColourMode::None),
        (BuildPath::Streaming, ColourMode::Lossless),
    ] {
        let options = BuildOptions { depth: Some(Depth::new(8).unwrap()), path, colours, ..Default::default() };
        let recorder = Recorder::default();
        build_mesh("spot", spot.clone(), &options, &recorder).unwrap();
        let stages = recorder.stages();
        let names = names(&stages);
        assert_eq!(names[0], "voxelize", "{path:?} {colours:?}: {names:?}");
        let attributes: Vec<_> = stages.iter().enumerate().filter(|(_, s)| s.0 == Stage::Attributes).collect();
        match (path, colours) {
            (_, ColourMode::None) => assert!(attributes.is_empty(), "{names:?}"),
            // The values and their encoding beside the structures: shown last, if at all.
            (BuildPath::InMemory, _) => assert!(attributes.iter().all(|a| a.0 == names.len() - 1), "{names:?}"),
            // The values in the voxelization, then their encoding, of no known length.
            _ => {
                assert_eq!(attributes.len(), 1, "{names:?}");
                assert_eq!(attributes[0].1.1, 0);
                assert!(names[..attributes[0].0].contains(&"voxelize"), "{names:?}");
            }
        }
        assert_totals_met(&stages);
    }
}
