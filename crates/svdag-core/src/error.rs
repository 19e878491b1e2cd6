//! Errors of the core library.
//!
//! Every fallible function returns [`Error`]. Variants that come from a file carry its path, so a
//! message printed on its own says which file is wrong and how.

use std::path::PathBuf;

/// Everything that can go wrong while loading, building, encoding or saving a structure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The file's extension names no format this crate reads.
    #[error("{}: unsupported input (expected .obj, .gltf, .glb, .ply, .stl, .off, .octree or .svdag)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// A mesh file could not be parsed (OBJ or glTF syntax, a missing buffer, a bad accessor).
    #[error("{}: {problem}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        problem: MeshProblem,
    },
    /// A mesh has no triangles at all.
    #[error("{}: the mesh has no triangles", path.display())]
    EmptyMesh {
        /// The file.
        path: PathBuf,
    },
    /// A vertex position is NaN or infinite.
    #[error("{}: vertex {index} has a non-finite position {position:?}", path.display())]
    NonFiniteVertex {
        /// The file.
        path: PathBuf,
        /// Index of the vertex in the loaded mesh.
        index: usize,
        /// Its position.
        position: [f32; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("{}: triangle {triangle} refers to vertex {index}, but the mesh has {vertices} vertices", path.display())]
    VertexIndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// Index of the triangle.
        triangle: usize,
        /// The bad vertex index.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// A depth outside [`Depth::MIN`](crate::Depth::MIN)..=[`Depth::MAX`](crate::Depth::MAX).
    #[error("depth {depth} is outside the supported range {}..={}", crate::Depth::MIN, crate::Depth::MAX)]
    DepthOutOfRange {
        /// The depth asked for.
        depth: u32,
    },
    /// Colours or normals were required of an input that does not store them (an `.octree`
    /// triple without a payload, an `.svdag` file without the section).
    #[error("{}: the input has no {missing} (required by --colours lossless|lossy or --normals)", path.display())]
    NoAttributes {
        /// The input.
        path: PathBuf,
        /// What is missing: `colours`, `normals` or `colours or normals`.
        missing: &'static str,
    },
    /// Colours given for another number of voxels than the structure has.
    #[error("{colours} colours for {voxels} voxels")]
    ColourCount {
        /// Colours given.
        colours: u64,
        /// Voxels of the structure.
        voxels: u64,
    },
    /// Colours that the tracer cannot address: more than `2^32 − 1` voxels, or a colour buffer
    /// past its word limit.
    #[error(
        "{voxels} coloured voxels need a colour buffer of {words} words, past the tracer's limits (fewer than 2^32 voxels, at most {limit} words)"
    )]
    TooLargeForAttributes {
        /// Voxels.
        voxels: u64,
        /// Words the buffer would take (0 when the voxels alone are too many).
        words: u64,
        /// [`ATTRIBUTE_BUFFER_MAX_WORDS`](crate::ATTRIBUTE_BUFFER_MAX_WORDS).
        limit: u64,
    },
    /// A colour buffer given with another structure than the one it was made for.
    #[error("the colour buffer was made for another structure than this {structure}")]
    AttributeBufferMismatch {
        /// The structure it was given with.
        structure: crate::StructureKind,
    },
    /// A grid frame that cannot be made (a bad `--bbox` or `--voxel-size`, or both a depth and
    /// a voxel size).
    #[error("bad grid frame: {why}")]
    BadGridFrame {
        /// What is wrong.
        why: &'static str,
    },
    /// Text that is not statistics as [`Stats::to_json`](crate::Stats::to_json) writes them.
    #[error("not svdag statistics: {0}")]
    BadStatsJson(String),
    /// An export whose format cannot hold a grid this deep.
    #[error("{format} holds grids up to depth {max_depth}; this one has depth {depth}")]
    TooLargeForExport {
        /// The format.
        format: &'static str,
        /// The grid's depth.
        depth: u32,
        /// The deepest the format takes.
        max_depth: u32,
    },
    /// A solid fill of a mesh that is not closed: the grid column `column` (its `x`, `y`) crosses
    /// the surface an odd number of times.
    #[error("{}: the mesh is not closed (the grid column x = {}, y = {} crosses its surface an odd number of times), so it has no inside to fill", path.display(), column[0], column[1])]
    OpenMesh {
        /// The mesh.
        path: PathBuf,
        /// The column's `x` and `y`.
        column: [u32; 2],
    },
    /// A solid fill that cannot be made this way.
    #[error("{}: {why}", path.display())]
    SolidFill {
        /// The mesh.
        path: PathBuf,
        /// Why.
        why: &'static str,
    },
    /// A region `i/N` that is not one: `N` not a power of 8, `i ≥ N`, regions too small for the
    /// depth, or an input a region build does not take.
    #[error("region {region}: {why}")]
    BadRegion {
        /// The region as given.
        region: String,
        /// What is wrong.
        why: &'static str,
    },
    /// A merge was given an incomplete set of parts.
    #[error("{} of the {count} parts are missing: regions {}{}", missing.len() + more, list_indices(missing), if *more > 0 { format!(" and {more} more") } else { String::new() })]
    MissingParts {
        /// The number of regions of the build (`N`; 0 when no part was given).
        count: u64,
        /// The first missing region indices.
        missing: Vec<u64>,
        /// How many more are missing.
        more: usize,
    },
    /// Two parts of a merge are of the same region.
    #[error("{} and {} are both region {region}", first.display(), second.display())]
    DuplicatePart {
        /// The region.
        region: String,
        /// One part.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// A part of a merge is of another build than the others.
    #[error("{} does not match {}: {what} differs", path.display(), other.display())]
    PartMismatch {
        /// The part.
        path: PathBuf,
        /// The part it was compared with.
        other: PathBuf,
        /// What differs.
        what: &'static str,
    },
    /// A mesh input was given without a voxelization depth.
    #[error("{}: a mesh needs a depth to be voxelized at", path.display())]
    DepthRequired {
        /// The mesh file.
        path: PathBuf,
    },
    /// A level outside `0..=depth`.
    #[error("level {level} is outside 0..={depth}")]
    LevelOutOfRange {
        /// The level asked for.
        level: u32,
        /// The deepest level allowed.
        depth: u32,
    },
    /// A depth was asked for that differs from the depth stored in the input file.
    #[error("{}: the file has depth {found}, but depth {requested} was asked for", path.display())]
    DepthMismatch {
        /// The file.
        path: PathBuf,
        /// The depth asked for.
        requested: u32,
        /// The file's depth.
        found: u32,
    },
    /// A voxel Morton code list is unsorted, has duplicates or codes outside the grid.
    #[error("invalid voxel list: {0}")]
    InvalidVoxels(#[from] VoxelProblem),
    /// A voxel set that a format cannot represent.
    #[error("{format} cannot hold an empty voxel set (its root would be a leaf)")]
    EmptyVoxelSet {
        /// The format.
        format: &'static str,
    },
    /// A value given as text (a command-line argument, a setting) does not parse.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// An ooc_svo_builder `.octree` triple is malformed.
    #[error("{}: {problem}", path.display())]
    Octree {
        /// The file that is wrong (header, nodes or data file).
        path: PathBuf,
        /// What is wrong.
        problem: OctreeProblem,
    },
    /// An `.svdag` file is malformed.
    #[error("{}: {problem}", path.display())]
    SvdagFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: SvdagFileProblem,
    },
    /// A word buffer breaks the brick encoding.
    #[error("invalid word buffer: {0}")]
    Encoding(#[from] EncodingError),
    /// A structure needs more words than 32-bit word pointers can address.
    #[error("the structure needs {words} words, more than 32-bit word pointers can address (2^32)")]
    TooLarge {
        /// Words the structure would need.
        words: u64,
    },
    /// A TDAG needs more words (or a level more nodes) than its 32-bit bit positions and
    /// references address.
    #[error(
        "the TDAG needs {words} words or nodes a level, more than its 32-bit bit positions (2^27 words) and references (2^21 nodes in one class of a level) address"
    )]
    TooLargeForTdag {
        /// Words the structure would need.
        words: u64,
    },
    /// Some work would need more memory than the [`MemoryBudget`](crate::MemoryBudget) allows.
    #[error(
        "{work} of {subject} is estimated to need {} MB, but the memory budget is {} MB",
        needed_bytes >> 20,
        budget_bytes >> 20
    )]
    OverBudget {
        /// What would run.
        work: BudgetedWork,
        /// What it would run on (a file name and grid, say).
        subject: String,
        /// Estimated peak bytes.
        needed_bytes: u64,
        /// Bytes the budget allows.
        budget_bytes: u64,
    },
    /// An input asks for more than a [`Limit`](crate::Limit) of the memory budget allows.
    #[error("{value} {limit} exceed the limit of {max} (the memory budget; raise it with SVDAG_MEMORY_BUDGET_MB)")]
    LimitExceeded {
        /// Which limit.
        limit: crate::Limit,
        /// What the input asks for.
        value: u64,
        /// The most allowed.
        max: u64,
    },
    /// An input or output path that is not a regular file (a device, a pipe, a folder).
    #[error("{}: not a regular file", path.display())]
    NotARegularFile {
        /// The path.
        path: PathBuf,
    },
    /// The caller cancelled the work through its [`Progress`](crate::Progress).
    #[error("cancelled")]
    Cancelled,
}

/// The kinds of work the [`MemoryBudget`](crate::MemoryBudget) guards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BudgetedWork {
    /// Voxel set, SVO and DAG built in memory.
    InMemoryBuild,
    /// The region-by-region DAG build.
    StreamingBuild,
    /// Rebuilding the SVO of a structure that kept only its DAG.
    SvoRebuild,
    /// Expanding a structure into its voxel list.
    Expansion,
    /// Verifying a structure (its voxel list, SVO and DAG together).
    Verification,
    /// Writing an ooc_svo_builder triple (voxel list and levels).
    OctreeExport,
    /// The TDAG every model makes for its statistics and its `tdag` structure.
    Tdag,
}

impl std::fmt::Display for BudgetedWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BudgetedWork::InMemoryBuild => "the in-memory build",
            BudgetedWork::StreamingBuild => "the streaming build",
            BudgetedWork::SvoRebuild => "rebuilding the SVO",
            BudgetedWork::Expansion => "expanding the voxels",
            BudgetedWork::Verification => "verifying",
            BudgetedWork::OctreeExport => "the .octree export",
            BudgetedWork::Tdag => "the TDAG of the statistics",
        })
    }
}

/// What is wrong with a list of voxel Morton codes.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum VoxelProblem {
    /// Two neighbouring codes are out of order or equal.
    #[error("codes {first} and {second} at positions {index} and {} are not strictly increasing", index + 1)]
    NotIncreasing {
        /// Position of the first of the two.
        index: usize,
        /// The code there.
        first: u64,
        /// The code after it.
        second: u64,
    },
    /// A code lies outside the grid.
    #[error("code {code} lies outside the {grid}³ grid")]
    OutsideGrid {
        /// The code.
        code: u64,
        /// The grid side.
        grid: u64,
    },
}

/// What is wrong with a mesh file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshProblem {
    /// A line of OBJ text does not parse.
    #[error("OBJ line {line}: {what}")]
    ObjLine {
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A PLY header line that does not parse.
    #[error("PLY header line {line}: {what}")]
    PlyHeader {
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A PLY record that cannot be read.
    #[error("PLY element {element:?}, record {index}: {what}")]
    PlyData {
        /// The element's name.
        element: String,
        /// The record, from 0.
        index: u64,
        /// What is wrong.
        what: &'static str,
    },
    /// An STL file that cannot be read.
    #[error("STL facet {facet}: {what}")]
    Stl {
        /// The facet, from 0.
        facet: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A line of an OFF file that does not parse.
    #[error("OFF line {line}: {what}")]
    Off {
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A GLB container whose header is malformed.
    #[error("GLB: {0}")]
    Glb(&'static str),
    /// The glTF JSON or GLB container does not parse.
    #[error("glTF: {0}")]
    Gltf(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// A glTF buffer cannot be loaded.
    #[error("glTF: buffer {index} ({uri}) cannot be loaded: {reason}")]
    GltfBuffer {
        /// The buffer's index.
        index: usize,
        /// Where it is: a path, `data URI` or `GLB chunk`.
        uri: String,
        /// Why.
        reason: GltfBufferProblem,
    },
    /// A glTF primitive that cannot be read.
    #[error("glTF: mesh {mesh:?} primitive {primitive}: {reason}")]
    GltfPrimitive {
        /// The mesh's name (empty when it has none).
        mesh: String,
        /// The primitive's index.
        primitive: usize,
        /// Why.
        reason: GltfPrimitiveProblem,
    },
    /// A glTF node that is its own ancestor.
    #[error("glTF: node {node} is its own ancestor (the node graph has a cycle)")]
    GltfNodeCycle {
        /// The node.
        node: usize,
    },
    /// A glTF reference to a scene, node or mesh that does not exist.
    #[error("glTF: {what} {index} does not exist")]
    GltfIndex {
        /// What kind of object.
        what: &'static str,
        /// The index.
        index: usize,
    },
    /// A glTF file with no scene to load.
    #[error("glTF: the file has no scene")]
    GltfNoScene,
    /// The mesh format was left out of this build (a Cargo feature).
    #[error("support for {0} was not compiled in (Cargo feature of svdag-core)")]
    FormatDisabled(&'static str),
    /// A line of an OBJ's material library does not parse.
    #[error("material library {file}, line {line}: {what}")]
    MtlLine {
        /// The library, as the OBJ names it.
        file: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong.
        what: &'static str,
    },
    /// A file the mesh refers to (a material library, a texture) cannot be loaded.
    /// [`Mesh::load_geometry`](crate::Mesh::load_geometry) loads the mesh without its colours.
    #[error("{kind} {uri} cannot be loaded: {reason} (loading the geometry alone ignores it)")]
    Resource {
        /// `material library` or `texture`.
        kind: &'static str,
        /// Where it is, as the mesh names it.
        uri: String,
        /// Why.
        reason: ResourceProblem,
    },
    /// The colours of a mesh built in code are inconsistent with its triangles.
    #[error("appearance: expected {0}")]
    Appearance(&'static str),
    /// A material names a material that the library does not define.
    #[error("material {0:?} is not in the material libraries")]
    UnknownMaterial(String),
}

/// Why a file a mesh refers to cannot be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResourceProblem {
    /// Its path leaves the mesh's folder (absolute, or through `..`).
    #[error("its path leaves the mesh's folder")]
    OutsideFolder,
    /// It is not a regular file.
    #[error("not a regular file")]
    NotARegularFile,
    /// It is larger than the input limit.
    #[error("larger than the input limit")]
    TooLarge,
    /// It cannot be read.
    #[error("{0}")]
    Io(#[source] std::io::Error),
    /// Its content does not decode.
    #[error("it does not decode: {0}")]
    Decode(String),
    /// Its format is not one this build reads.
    #[error("{0}")]
    Unsupported(&'static str),
}

/// Why a glTF buffer cannot be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GltfBufferProblem {
    /// Reading the file failed.
    #[error("{0}")]
    Io(#[source] std::io::Error),
    /// A data URI that is not base64 data.
    #[error("bad data URI")]
    BadDataUri,
    /// A GLB buffer with no binary chunk.
    #[error("the GLB file has no binary chunk")]
    NoBinaryChunk,
    /// A buffer larger than the memory budget.
    #[error("{bytes} bytes exceed the input limit of {max} (raise SVDAG_MEMORY_BUDGET_MB)")]
    TooLarge {
        /// Bytes declared.
        bytes: u64,
        /// The limit.
        max: u64,
    },
    /// A URI that is absolute or leaves the glTF's folder.
    #[error("the URI leaves the glTF's folder (absolute, or with ..)")]
    OutsideFolder,
    /// A URI naming a device, a pipe or a folder.
    #[error("not a regular file")]
    NotARegularFile,
    /// The buffer is shorter than its declared byte length.
    #[error("{actual} bytes, but the buffer declares {declared}")]
    TooShort {
        /// Bytes declared.
        declared: u64,
        /// Bytes found.
        actual: u64,
    },
}

/// Why a glTF primitive cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GltfPrimitiveProblem {
    /// A reference to an accessor, buffer view or buffer that does not exist.
    #[error("{what} {index} does not exist")]
    BadReference {
        /// What kind of object.
        what: &'static str,
        /// The index.
        index: usize,
    },
    /// An accessor that cannot be read as positions or indices.
    #[error("accessor {accessor}: {why}")]
    BadAccessor {
        /// The accessor.
        accessor: usize,
        /// Why.
        why: &'static str,
    },
    /// More vertices than 32-bit indices address.
    #[error("more than 2^32 vertices")]
    TooManyVertices,
    /// No POSITION attribute.
    #[error("no POSITION attribute")]
    NoPositions,
    /// An index that names no vertex.
    #[error("index {index} out of range for {vertices} vertices")]
    IndexOutOfRange {
        /// The index.
        index: u32,
        /// Vertices of the primitive.
        vertices: u32,
    },
}

/// A value given as text that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseError {
    /// Not one of the names of an enum.
    #[error("unknown {what} {found:?} (expected {expected})")]
    UnknownName {
        /// What was being parsed.
        what: &'static str,
        /// The text.
        found: String,
        /// The names accepted.
        expected: &'static str,
    },
    /// A camera's component is not a number.
    #[error("camera: {0:?} is not a number")]
    CameraNumber(String),
    /// A camera with a wrong number of components.
    #[error("a camera is 10 numbers (eye, target, up, fov), got {0}")]
    CameraArity(usize),
    /// A camera with non-finite numbers or a field of view outside (0, 180).
    #[error("camera numbers must be finite and the field of view in (0, 180)")]
    CameraRange,
    /// A camera whose eye is its target, or whose up vector is zero or parallel to the view.
    #[error("degenerate camera: the eye must differ from the target and up must not be zero or along the view")]
    CameraDegenerate,
    /// A box (`--bbox`) that is not `minx,miny,minz,maxx,maxy,maxz`: six finite numbers, each
    /// minimum at or below its maximum.
    #[error("a box is minx,miny,minz,maxx,maxy,maxz: {0}")]
    BadBox(&'static str),
    /// An environment variable that must be a whole number is not one.
    #[error("{name}={found:?} is not a whole number")]
    EnvNumber {
        /// The variable.
        name: &'static str,
        /// Its value.
        found: String,
    },
}

/// What is wrong with an ooc_svo_builder `.octree` / `.octreenodes` / `.octreedata` triple.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OctreeProblem {
    /// The header is not `#octreeheader 1 ... END` with the keys it needs.
    #[error("bad header: {0}")]
    BadHeader(OctreeHeaderProblem),
    /// The header's version is not 1.
    #[error("unsupported octree header version {0} (expected 1)")]
    UnsupportedVersion(String),
    /// `gridlength` is not a power of two in the supported depth range.
    #[error("gridlength {0} is not a power of two between 4 and 2^21")]
    BadGridLength(u64),
    /// The file is shorter than its header says.
    #[error("truncated: expected {expected} bytes ({records} records), found {actual}")]
    Truncated {
        /// Bytes the header implies.
        expected: u64,
        /// Records the header announces.
        records: u64,
        /// Bytes found.
        actual: u64,
    },
    /// The file is longer than its header says: the record count does not match.
    #[error("size mismatch: the header announces {records} records ({expected} bytes), the file has {actual} bytes")]
    SizeMismatch {
        /// Bytes the header implies.
        expected: u64,
        /// Records the header announces.
        records: u64,
        /// Bytes found.
        actual: u64,
    },
    /// A child index lies outside the node array.
    #[error("node {node}: child slot {slot} points to node {child}, outside the {nodes} nodes")]
    ChildOutOfRange {
        /// The parent node's index.
        node: u64,
        /// The child slot.
        slot: u8,
        /// The child index it points to.
        child: i128,
        /// Number of nodes in the file.
        nodes: u64,
    },
    /// A child index is not before its parent (a forward or cyclic reference).
    #[error(
        "node {node}: child slot {slot} points to node {child}, which is not written before its parent (forward or cyclic reference)"
    )]
    ChildNotBeforeParent {
        /// The parent node's index.
        node: u64,
        /// The child slot.
        slot: u8,
        /// The child index.
        child: u64,
    },
    /// A node is the child of more than one parent, so the file is not a tree.
    #[error("node {node} is the child of more than one parent")]
    SharedNode {
        /// The node's index.
        node: u64,
    },
    /// A leaf is not at the voxel level, or an interior node is.
    #[error("node {node} at level {level}: {what} (voxels are at level {depth})")]
    WrongLevel {
        /// The node's index.
        node: u64,
        /// Its level (root = 0).
        level: u32,
        /// The voxel level.
        depth: u32,
        /// What is wrong.
        what: &'static str,
    },
    /// A leaf's data index is outside the data file.
    #[error("leaf {node}: data index {data} is outside the {n_data} data records")]
    DataOutOfRange {
        /// The leaf's node index.
        node: u64,
        /// Its data index.
        data: u64,
        /// Data records in the file.
        n_data: u64,
    },
    /// A payload record's Morton code differs from the leaf's path from the root.
    #[error("data record {data} has Morton code {found}, but the path of the leaf that points to it is {expected}")]
    MortonMismatch {
        /// The data index.
        data: u64,
        /// The code in the record.
        found: u64,
        /// The code of the path.
        expected: u64,
    },
    /// Some nodes cannot be reached from the root (the last record).
    #[error("{unreachable} of {nodes} nodes are not reachable from the root")]
    Unreachable {
        /// How many.
        unreachable: u64,
        /// Of how many.
        nodes: u64,
    },
}

/// How an `.octree` text header is malformed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OctreeHeaderProblem {
    /// The first word is not `#octreeheader`.
    #[error("the file does not start with #octreeheader")]
    NoMagic,
    /// No version after `#octreeheader`.
    #[error("no version after #octreeheader")]
    NoVersion,
    /// A key at the end of the file with no value.
    #[error("{0} has no value")]
    NoValue(String),
    /// A value that is not a whole number.
    #[error("{key} {value:?} is not a number")]
    NotANumber {
        /// The key.
        key: String,
        /// Its value.
        value: String,
    },
    /// No `END`.
    #[error("no END")]
    NoEnd,
    /// A required key is missing.
    #[error("no {0}")]
    MissingKey(&'static str),
    /// `n_nodes` is 0 or above `2^32`.
    #[error("n_nodes {0} is outside 1..=2^32")]
    NodeCount(u64),
}

/// What is wrong with an `.svdag` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SvdagFileProblem {
    /// The file does not start with the `.svdag` magic bytes.
    #[error("not an .svdag file (wrong magic bytes)")]
    BadMagic,
    /// The format version is not one this build reads.
    #[error("unsupported .svdag version {found} (this build reads versions 1 to {supported})")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The structure kind is none of 0 (SVO), 1 (DAG), 2 (TDAG) and 3 (part).
    #[error("bad header: unknown structure kind {0}")]
    UnknownKind(u32),
    /// The file is a part of a region build (kind 3), not a whole structure.
    #[error("a part of a region build (one region's DAG), not a whole model: merge the parts with `svdag merge`")]
    IsPart,
    /// A part was expected (a region build's output) and the file is a whole structure.
    #[error("not a part of a region build (structure kind 3): parts come from `svdag build --region i/N`")]
    NotPart,
    /// The part section is malformed (what is wrong).
    #[error("bad part section: {0}")]
    BadPart(&'static str),
    /// The colour section is malformed (what is wrong).
    #[error("bad colour section: {0}")]
    BadColours(&'static str),
    /// The normal section is malformed (what is wrong).
    #[error("bad normal section: {0}")]
    BadNormals(&'static str),
    /// A TDAG of an older layout, no longer read: version 1 (word pointers carrying symmetries)
    /// or version 2 (per-level class numbers, two-word class records).
    #[error("a version-{version} TDAG (an older layout, no longer read): rebuild it from its source with this version")]
    OldTdagLayout {
        /// The version in the file.
        version: u32,
    },
    /// The depth is outside the supported range.
    #[error("bad header: depth {0} out of range")]
    DepthOutOfRange(u32),
    /// The grid frame is not a finite cube of positive side.
    #[error("bad header: grid frame origin {origin:?} side {side} is not a finite cube")]
    BadFrame {
        /// The origin stored.
        origin: [f64; 3],
        /// The side stored.
        side: f64,
    },
    /// A reserved header field (bytes 20–23 or 76–79) is not zero.
    #[error("bad header: reserved bytes are not zero")]
    ReservedNotZero,
    /// The header's voxel count differs from the body's.
    #[error("the header says {header} voxels, the body holds {body}")]
    VoxelCountMismatch {
        /// The count in the header.
        header: u64,
        /// The count of the body.
        body: u64,
    },
    /// The file is shorter or longer than its header says.
    #[error("size mismatch: the header implies {expected} bytes, the file has {actual}")]
    SizeMismatch {
        /// Bytes implied by the header.
        expected: u64,
        /// Bytes found.
        actual: u64,
    },
    /// The checksum over header and body does not match: the file is corrupt.
    #[error("checksum mismatch: stored {stored:#010x}, computed {computed:#010x} (the file is corrupt)")]
    ChecksumMismatch {
        /// The checksum stored in the file.
        stored: u32,
        /// The checksum of the bytes read.
        computed: u32,
    },
    /// The body is not a valid word buffer.
    #[error("{0}")]
    Encoding(EncodingError),
}

/// How a word buffer breaks the brick encoding; word indices point at the offending word.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum EncodingError {
    /// The buffer ends inside a node.
    #[error("node at word {node} (level {level}) runs past the end of the {len}-word buffer")]
    Truncated {
        /// Word index of the node.
        node: u32,
        /// Its level.
        level: u32,
        /// Length of the buffer.
        len: usize,
    },
    /// A header word has bits set above the child mask.
    #[error("node at word {node} (level {level}): header {header:#010x} has reserved bits set")]
    ReservedBits {
        /// Word index of the node.
        node: u32,
        /// Its level.
        level: u32,
        /// The header word.
        header: u32,
    },
    /// A node other than an empty root has no children or no voxels.
    #[error("node at word {node} (level {level}) is empty (empty subtrees are never stored)")]
    EmptyNode {
        /// Word index of the node.
        node: u32,
        /// Its level.
        level: u32,
    },
    /// The nodes of a level do not tile the words after the level above, in order: a pointer
    /// leads elsewhere than to the start of a node of the next level, or a word is unreferenced.
    #[error("level {level}: expected a node at word {expected}, but the next pointer target is word {found}")]
    BadLayout {
        /// The level whose layout is broken.
        level: u32,
        /// Where the next node must start.
        expected: u64,
        /// The pointer target found.
        found: u64,
    },
    /// Words remain after the voxel level's bricks.
    #[error("{extra} words follow the last brick")]
    TrailingWords {
        /// How many.
        extra: usize,
    },
    /// An SVO node is referenced by more than one parent.
    #[error("SVO node at word {node} (level {level}) has more than one parent")]
    SharedSvoNode {
        /// Word index of the node.
        node: u32,
        /// Its level.
        level: u32,
    },
    /// A TDAG buffer breaks its compact layout (`docs/formats.md`).
    #[error("TDAG level {level}: {problem}")]
    BadTdag {
        /// The level the problem is found at.
        level: u32,
        /// What is wrong.
        problem: TdagProblem,
    },
    /// A buffer of one kind was given where the other was needed.
    #[error("expected {expected} words, found {found} words")]
    WrongKind {
        /// The kind needed.
        expected: crate::StructureKind,
        /// The buffer's kind.
        found: crate::StructureKind,
    },
    /// A DAG level holds two identical nodes, so the DAG is not minimal.
    #[error("DAG nodes at words {first} and {second} (level {level}) are identical: the DAG is not minimal")]
    DuplicateDagNode {
        /// The first node's word index.
        first: u32,
        /// The second node's word index.
        second: u32,
        /// Their level.
        level: u32,
    },
}

/// Result with the crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Whether the error is about a mesh's colours alone (a material library, a texture, a
    /// material name, a texture's size), so that the geometry would load without them.
    pub fn is_colour_problem(&self) -> bool {
        matches!(
            self,
            Error::Mesh {
                problem: MeshProblem::Resource { .. }
                    | MeshProblem::MtlLine { .. }
                    | MeshProblem::UnknownMaterial(_)
                    | MeshProblem::Appearance(_),
                ..
            } | Error::LimitExceeded { limit: crate::Limit::TextureTexels, .. }
        )
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

/// What is wrong with a TDAG word buffer ([`EncodingError::BadTdag`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TdagProblem {
    /// More words than 32-bit bit positions address.
    #[error("{words} words, more than a TDAG holds (2^27)")]
    TooManyWords {
        /// Words of the buffer.
        words: u64,
    },
    /// The buffer is shorter than its directory.
    #[error("{len} words, shorter than the {needed}-word directory")]
    Directory {
        /// Words of the buffer.
        len: u64,
        /// Words of the directory.
        needed: u64,
    },
    /// The directory names another number of levels than the depth has.
    #[error("the directory holds {found} interior levels, the depth {expected}")]
    LevelCount {
        /// Levels in the directory.
        found: u32,
        /// `D − 2`.
        expected: u32,
    },
    /// Reserved bits of a descriptor's first word are set.
    #[error("descriptor word {info:#010x} has reserved bits set")]
    ReservedBits {
        /// The word.
        info: u32,
    },
    /// The root level holds another number of nodes than one.
    #[error("{found} nodes where the root level holds {expected}")]
    NodeCount {
        /// Nodes found.
        found: u64,
        /// Nodes expected.
        expected: u64,
    },
    /// A level's codes (class and index in it) and a symmetry do not fit 32 bits.
    #[error("codes of {bits} bits leave no room for a symmetry in 32")]
    CodeWidth {
        /// Bits of the level's codes.
        bits: u32,
    },
    /// A class record names another reference width than the level's, or holds nodes it cannot
    /// (an empty mask below the root; at the root level, any class but 0, which holds the root).
    #[error("class {class} disagrees with its level (width, or nodes it cannot hold)")]
    Class {
        /// The class.
        class: u32,
    },
    /// A region does not start where the one before it ends.
    #[error("the {what} must start at word {expected}, not {found}")]
    Misplaced {
        /// Which region.
        what: &'static str,
        /// Where it must start.
        expected: u64,
        /// Where it is said to start.
        found: u32,
    },
    /// The regions run past the end of the buffer.
    #[error("its regions need {needed} words, the buffer has {len}")]
    Truncated {
        /// Words needed.
        needed: u64,
        /// Words of the buffer.
        len: u64,
    },
    /// A reference width is not the one the level needs.
    #[error("references are {found} bits wide, the level needs {expected}")]
    RefBits {
        /// Width found.
        found: u32,
        /// Width needed.
        expected: u32,
    },
    /// A reference leads to no node of the next level, names no symmetry, or (from the last
    /// interior level) to no brick.
    #[error("reference {rank} of node {node} ({value:#010x}) leads nowhere")]
    Reference {
        /// Index of the node in its level.
        node: u32,
        /// Rank of the reference among the node's.
        rank: u32,
        /// The value read.
        value: u32,
    },
    /// Two nodes of the level are identical, so the TDAG is not minimal.
    #[error("node {node} repeats an earlier node of its level")]
    DuplicateNode {
        /// Index of the repeated node.
        node: u32,
    },
    /// A node is referenced by no node of the level above.
    #[error("node {node} is referenced by no node of the level above")]
    Unreferenced {
        /// Index of the node.
        node: u32,
    },
    /// Bits after a class's last reference are not zero.
    #[error("padding bits after a class's references are set")]
    Padding,
}

/// Region indices as `0, 5, 9`.
fn list_indices(indices: &[u64]) -> String {
    indices.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
}
