//! The Stanford PLY reader (issue 12), a small one of its own: the header's elements and
//! properties, then the body in ASCII, binary little-endian or binary big-endian.
//!
//! Terms: an **element** is a named record type with a count (`vertex`, `face`, anything else);
//! a **property** is a scalar (`char`…`double`, or their `int8`…`float64` names) or a **list**
//! (a count, then that many items). Vertices give `x`, `y`, `z` and, when present, `red`,
//! `green`, `blue` (8-bit sRGB, or floats in `[0, 1]`), kept as vertex colours; faces give their
//! first list property named `vertex_indices` or `vertex_index` (else their first list), fanned
//! into triangles; every other element and property is read past and ignored.
//!
//! Nothing in the file is trusted: counts are checked against the bytes that are left before
//! anything is allocated for them, lists against the same, indices against the vertex count, and
//! the triangle count against the memory budget as it grows.

use crate::budget::{Limit, MemoryBudget};
use crate::error::MeshProblem;
use crate::mesh::{Appearance, Material, Mesh};
use crate::{Error, Result};
use std::path::Path;

/// Bytes a PLY header may take (real ones take a few hundred).
const MAX_HEADER_BYTES: usize = 64 * 1024;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn bytes(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(Scalar, String),
    List(Scalar, Scalar, String),
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

/// A cursor over the body, in one of the three encodings.
struct Body<'a> {
    bytes: &'a [u8],
    at: usize,
    format: Format,
}

impl Body<'_> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }

    /// The next value of type `s`, as `f64`; `None` at the end or on a token that is no number.
    fn value(&mut self, s: Scalar) -> Option<f64> {
        if self.format == Format::Ascii {
            let rest = &self.bytes[self.at..];
            let start = rest.iter().position(|b| !b.is_ascii_whitespace())?;
            let len = rest[start..].iter().position(|b| b.is_ascii_whitespace()).unwrap_or(rest.len() - start);
            self.at += start + len;
            let token = std::str::from_utf8(&rest[start..start + len]).ok()?;
            return if s.is_integer() {
                token.parse::<i64>().ok().map(|v| v as f64)
            } else {
                token.parse::<f64>().ok()
            };
        }
        let n = s.bytes();
        let raw = self.bytes.get(self.at..self.at + n)?;
        self.at += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        if self.format == Format::Big {
            b[..n].reverse();
        }
        Some(match s {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }
}

/// Parses PLY `bytes` (`path` goes into errors) within `budget`; `colours` keeps vertex colours.
pub(super) fn parse(path: &Path, bytes: &[u8], budget: &MemoryBudget, colours: bool) -> Result<Mesh> {
    let fail = |problem| Error::Mesh { path: path.to_owned(), problem };
    let header_fail = |line, what| fail(MeshProblem::PlyHeader { line, what });
    let (format, elements, body_start) = header(bytes).map_err(|(line, what)| header_fail(line, what))?;
    let mut body = Body { bytes, at: body_start, format };
    // The smallest a record of an element can be: its scalars, one count a list.
    let min_record = |e: &Element| {
        let per: usize = e
            .properties
            .iter()
            .map(|p| match (p, format) {
                (_, Format::Ascii) => 2, // a digit and a separator
                (Property::Scalar(s, _), _) => s.bytes(),
                (Property::List(c, _, _), _) => c.bytes(),
            })
            .sum();
        per.max(1)
    };
    let mut positions: Vec<[f32; 3]> = Vec::new();
    let mut vertex_colours: Vec<[f32; 4]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut seen_vertices = false;
    for e in &elements {
        let data_fail = |index: u64, what| fail(MeshProblem::PlyData { element: e.name.clone(), index, what });
        if e.count.saturating_mul(min_record(e) as u64) > body.left() as u64 {
            return Err(data_fail(0, "the file ends before the element's records"));
        }
        let is_vertex = e.name == "vertex";
        let is_face = e.name == "face";
        if is_vertex && seen_vertices {
            return Err(data_fail(0, "a second vertex element"));
        }
        // Where the wanted properties are.
        let find = |n: &str| e.properties.iter().position(|p| matches!(p, Property::Scalar(_, name) if name == n));
        let (xyz, rgb) = if is_vertex {
            let xyz = [find("x"), find("y"), find("z")];
            if xyz.iter().any(Option::is_none) {
                return Err(data_fail(0, "a vertex element without x, y and z"));
            }
            (xyz.map(|i| i.unwrap_or(0)), [find("red"), find("green"), find("blue")])
        } else {
            ([0; 3], [None; 3])
        };
        let with_colours = colours && is_vertex && rgb.iter().all(Option::is_some);
        let list_at = if is_face {
            let named = e
                .properties
                .iter()
                .position(|p| matches!(p, Property::List(_, _, n) if n == "vertex_indices" || n == "vertex_index"));
            let first = e.properties.iter().position(|p| matches!(p, Property::List(..)));
            match named.or(first) {
                Some(i) => Some(i),
                None => return Err(data_fail(0, "a face element without a list of vertex indices")),
            }
        } else {
            None
        };
        if is_vertex {
            seen_vertices = true;
            positions.reserve(e.count as usize);
            if with_colours {
                vertex_colours.reserve(e.count as usize);
            }
        }
        let mut scalars = vec![0f64; e.properties.len()];
        let mut indices: Vec<f64> = Vec::new();
        for r in 0..e.count {
            for (k, p) in e.properties.iter().enumerate() {
                match p {
                    Property::Scalar(s, _) => {
                        scalars[k] =
                            body.value(*s).ok_or_else(|| data_fail(r, "a value is missing or not a number"))?;
                    }
                    Property::List(c, item, _) => {
                        let n = body.value(*c).ok_or_else(|| data_fail(r, "a list count is missing"))?;
                        if !(n >= 0.0 && n.fract() == 0.0) {
                            return Err(data_fail(r, "a list count that is not a count"));
                        }
                        let min_item = if format == Format::Ascii { 2 } else { item.bytes() };
                        if n * min_item as f64 > body.left() as f64 {
                            return Err(data_fail(r, "a list longer than the rest of the file"));
                        }
                        let keep = Some(k) == list_at;
                        if keep {
                            indices.clear();
                        }
                        for _ in 0..n as u64 {
                            let v = body.value(*item).ok_or_else(|| data_fail(r, "a list item is missing"))?;
                            if keep {
                                indices.push(v);
                            }
                        }
                    }
                }
            }
            if is_vertex {
                positions.push(xyz.map(|i| scalars[i] as f32));
                if with_colours {
                    let channel = |i: Option<usize>, s: Scalar| {
                        let v = scalars[i.unwrap_or(0)];
                        let byte = if s == Scalar::F32 || s == Scalar::F64 {
                            (v.clamp(0.0, 1.0) * 255.0).round()
                        } else {
                            v.clamp(0.0, 255.0)
                        };
                        crate::decode_srgb(byte as u8)
                    };
                    let kind = |i: Option<usize>| match &e.properties[i.unwrap_or(0)] {
                        Property::Scalar(s, _) => *s,
                        Property::List(..) => Scalar::U8,
                    };
                    vertex_colours.push([
                        channel(rgb[0], kind(rgb[0])),
                        channel(rgb[1], kind(rgb[1])),
                        channel(rgb[2], kind(rgb[2])),
                        1.0,
                    ]);
                }
            } else if is_face {
                if !seen_vertices {
                    return Err(data_fail(r, "faces before the vertex element"));
                }
                if indices.len() < 3 {
                    return Err(data_fail(r, "a face needs three vertices"));
                }
                let vertices = positions.len();
                let corner = |v: f64, triangle: usize| {
                    if v >= 0.0 && v.fract() == 0.0 && v < vertices as f64 {
                        Ok(v as u32)
                    } else {
                        Err(Error::VertexIndexOutOfRange {
                            path: path.to_owned(),
                            triangle,
                            index: if v >= 0.0 && v < f64::from(u32::MAX) { v as u32 } else { u32::MAX },
                            vertices,
                        })
                    }
                };
                let first = corner(indices[0], triangles.len())?;
                for w in indices[1..].windows(2) {
                    let t = triangles.len();
                    triangles.push([first, corner(w[0], t)?, corner(w[1], t)?]);
                }
                Limit::Triangles.check(triangles.len() as u64, budget)?;
            }
        }
    }
    let appearance = (!vertex_colours.is_empty()).then(|| Appearance {
        materials: vec![Material::default()],
        triangle_materials: vec![0; triangles.len()],
        corner_colours: triangles.iter().flat_map(|t| t.map(|i| vertex_colours[i as usize])).collect(),
        ..Default::default()
    });
    let appearance = appearance.filter(Appearance::is_coloured);
    Ok(Mesh { positions, triangles, appearance })
}

/// The header: the format, the elements, and where the body starts; or the line (from 1) and
/// what is wrong.
fn header(bytes: &[u8]) -> std::result::Result<(Format, Vec<Element>, usize), (usize, &'static str)> {
    let end_tag = b"end_header";
    let window = &bytes[..bytes.len().min(MAX_HEADER_BYTES)];
    let mut at = 0;
    let mut line_no = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        line_no += 1;
        let rest = &window[at..];
        let Some(len) = rest.iter().position(|&b| b == b'\n') else {
            return Err((
                line_no,
                if bytes.len() > MAX_HEADER_BYTES {
                    "the header is longer than 64 KiB"
                } else {
                    "the header has no end_header line"
                },
            ));
        };
        let line = std::str::from_utf8(&rest[..len]).map_err(|_| (line_no, "a header line that is not text"))?;
        at += len + 1;
        let mut words = line.split_ascii_whitespace();
        let first = words.next();
        if line_no == 1 {
            if line.trim_end() != "ply" {
                return Err((1, "the file does not start with ply"));
            }
            continue;
        }
        match first {
            None | Some("comment" | "obj_info") => {}
            Some("format") => {
                format = Some(match (words.next(), words.next()) {
                    (Some("ascii"), Some("1.0")) => Format::Ascii,
                    (Some("binary_little_endian"), Some("1.0")) => Format::Little,
                    (Some("binary_big_endian"), Some("1.0")) => Format::Big,
                    _ => {
                        return Err((
                            line_no,
                            "an unknown format (ascii, binary_little_endian or binary_big_endian 1.0)",
                        ));
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count)) = (words.next(), words.next()) else {
                    return Err((line_no, "an element needs a name and a count"));
                };
                let count = count.parse::<u64>().map_err(|_| (line_no, "an element count that is not a count"))?;
                elements.push(Element { name: name.to_owned(), count, properties: Vec::new() });
            }
            Some("property") => {
                let e = elements.last_mut().ok_or((line_no, "a property before any element"))?;
                let p = match words.next() {
                    Some("list") => {
                        let c = words.next().and_then(Scalar::parse).ok_or((line_no, "an unknown list count type"))?;
                        let item =
                            words.next().and_then(Scalar::parse).ok_or((line_no, "an unknown list item type"))?;
                        if !c.is_integer() {
                            return Err((line_no, "a list count type that is not an integer"));
                        }
                        Property::List(c, item, words.next().ok_or((line_no, "a property needs a name"))?.to_owned())
                    }
                    Some(t) => {
                        let s = Scalar::parse(t).ok_or((line_no, "an unknown property type"))?;
                        Property::Scalar(s, words.next().ok_or((line_no, "a property needs a name"))?.to_owned())
                    }
                    None => return Err((line_no, "a property needs a type")),
                };
                e.properties.push(p);
            }
            Some(w) if w.as_bytes() == end_tag => {
                let format = format.ok_or((line_no, "no format line before end_header"))?;
                return Ok((format, elements, at));
            }
            Some(_) => return Err((line_no, "an unknown header line")),
        }
    }
}
