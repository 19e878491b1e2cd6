//! What colours a mesh (issue 11): the first byte picks an MTL material library (text) or a
//! texture, PNG or JPEG as the loaders tell them by their bytes (its header read as a loader
//! reads it, decoded within a budget as a build decodes it, then sampled at a few points in every
//! wrap mode).
#![no_main]

use libfuzzer_sys::fuzz_target;
use svdag_core::{MemoryBudget, Mesh, Texture, Wrap};

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode % 2 == 0 {
        let _ = Mesh::load_mtl_from("fuzz.mtl", &mut std::io::Cursor::new(rest));
        return;
    }
    let budget = MemoryBudget::bytes(64 << 20);
    let mesh = std::path::Path::new("fuzz.obj");
    // What a loader reads of the texture (its header), then what the build decodes: a texture
    // decodes only where its header reads, to the size the header gives.
    let header = Texture::size_from_header(mesh, "fuzz.texture", rest, &budget);
    let decoded = Texture::decode(mesh, "fuzz.texture", rest, &budget);
    match (&header, &decoded) {
        (Err(e), Ok(_)) => panic!("decoded a texture whose header was refused: {e}"),
        (Ok(size), Ok(t)) => assert_eq!(*size, (t.width, t.height)),
        _ => {}
    }
    if let Ok(mut t) = decoded {
        assert_eq!(t.texels.len() as u64, u64::from(t.width) * u64::from(t.height));
        for wrap in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
            t.wrap = [wrap; 2];
            for uv in [[0.0, 0.0], [0.5, 0.5], [-3.7, 12.2], [1e20, -1e20], [f64::NAN, 0.5]] {
                let c = t.sample(uv);
                assert!(c.iter().all(|x| (0.0..=1.0).contains(x)), "{c:?}");
            }
        }
    }
});
