//! The `svdag` binary as a library, so that tests can reach it: the command line ([`cli`]), its
//! progress bars ([`progress`]), PNG output ([`png`]), the egui viewer ([`viewer`]) and the
//! bundled default model ([`default_model`]). In the browser build (`wasm32`) only the viewer,
//! the model and the page's side (the `web` and `web_worker` modules) are compiled.
#![forbid(unsafe_code)]

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub mod png;
#[cfg(not(target_arch = "wasm32"))]
pub mod progress;
pub mod viewer;
#[cfg(target_arch = "wasm32")]
pub mod web;
#[cfg(target_arch = "wasm32")]
pub mod web_worker;

/// The bundled default model: Keenan Crane's "Spot" cow (public domain), embedded in the binary.
pub mod default_model {
    /// Its name, as shown in output.
    pub const NAME: &str = "spot.obj (bundled)";
    /// The OBJ text.
    pub const OBJ: &[u8] = include_bytes!("../../../assets/models/spot.obj");
    /// Its material library and texture, which the OBJ names.
    pub const FILES: [(&str, &[u8]); 2] = [
        ("spot.mtl", include_bytes!("../../../assets/models/spot.mtl")),
        ("spot_texture.png", include_bytes!("../../../assets/models/spot_texture.png")),
    ];
    /// The depth it is built at unless told otherwise.
    #[cfg(not(target_arch = "wasm32"))]
    pub const DEPTH: u32 = crate::cli::DEFAULT_MESH_DEPTH;
    /// The depth the viewer opens it at: 512³ on the desktop; 256³ in the browser, where the
    /// build runs on one thread and must take a few seconds at most.
    #[cfg(not(target_arch = "wasm32"))]
    pub const VIEWER_DEPTH: u32 = DEPTH - 1;
    /// The depth the viewer opens it at: 512³ on the desktop; 256³ in the browser, where the
    /// build runs on one thread and must take a few seconds at most.
    #[cfg(target_arch = "wasm32")]
    pub const VIEWER_DEPTH: u32 = 8;

    /// The mesh without its colours (what the viewer shows, so far).
    pub fn geometry() -> svdag_core::Result<svdag_core::Mesh> {
        svdag_core::Mesh::load_obj_from(NAME, &mut std::io::Cursor::new(OBJ))
    }

    /// The mesh, with its colours.
    pub fn mesh() -> svdag_core::Result<svdag_core::Mesh> {
        let budget = svdag_core::MemoryBudget::from_environment();
        svdag_core::Mesh::load_obj_with(NAME, &mut std::io::Cursor::new(OBJ), &file, &budget)
    }

    /// The model built as `options` asks, its load timed in its statistics: its texture decoded
    /// beside the first pass, as a mesh file's is ([`svdag_core::build_obj_with`]).
    pub fn build(
        options: &svdag_core::BuildOptions,
        progress: &dyn svdag_core::Progress,
    ) -> svdag_core::Result<svdag_core::Model> {
        svdag_core::build_obj_with(NAME, OBJ, &file, options, progress)
    }

    /// One of the files the OBJ names, by its name as written.
    fn file(name: &str) -> Option<Vec<u8>> {
        FILES.iter().find(|(n, _)| *n == name).map(|(_, b)| b.to_vec())
    }
}
