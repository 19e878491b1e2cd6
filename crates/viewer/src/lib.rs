//! The `svdag` binary as a library, so that tests can reach it: the command line ([`cli`]), its
//! progress bars ([`progress`]), PNG output ([`png`]), the egui viewer ([`viewer`]) and the
//! bundled default model ([`default_model`]).

pub mod cli;
pub mod png;
pub mod progress;
pub mod viewer;

/// The bundled default model: Keenan Crane's "Spot" cow (public domain), embedded in the binary.
pub mod default_model {
    /// Its name, as shown in output.
    pub const NAME: &str = "spot.obj (bundled)";
    /// The OBJ text.
    pub const OBJ: &[u8] = include_bytes!("../../../assets/models/spot.obj");
    /// The depth it is built at unless told otherwise.
    pub const DEPTH: u32 = crate::cli::DEFAULT_MESH_DEPTH;

    /// The mesh.
    pub fn mesh() -> svdag_core::Result<svdag_core::Mesh> {
        svdag_core::Mesh::load_obj_from(NAME, &mut std::io::Cursor::new(OBJ))
    }
}
