//! # svdag-gpu
//!
//! The GPU side of svdag: the WGSL that reads the brick encoding of
//! [`svdag_core::encode`]. Every WGSL file lives in the workspace's `shaders/` folder and is
//! embedded here; the tests validate each with naga and check that the constants the WGSL defines
//! agree with the Rust ones. (The traversal kernels, device set-up and headless rendering build on
//! this module.)
#![deny(missing_docs)]
#![forbid(unsafe_code)]

/// `shaders/encoding.wgsl`: decoding of header words, child ranks and brick bits.
pub const ENCODING_WGSL: &str = include_str!("../../../shaders/encoding.wgsl");

/// Every WGSL module, by file name.
pub const SHADERS: &[(&str, &str)] = &[("encoding.wgsl", ENCODING_WGSL)];

/// The mask of header bits the WGSL reads, which must equal the Rust encoder's.
pub const HEADER_MASK_BITS: u32 = svdag_core::encode::HEADER_MASK_BITS;
