//! What colours a mesh (issue 11): the first byte picks an MTL material library (text) or a
//! texture, PNG or JPEG as the loaders tell them by their bytes (decoded within a budget, then
//! sampled at a few points in every wrap mode).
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
    if let Ok(mut t) = Texture::decode(std::path::Path::new("fuzz.obj"), "fuzz.texture", rest, &budget) {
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
