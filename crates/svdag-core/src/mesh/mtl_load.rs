//! Wavefront MTL material libraries, the part that colours a surface: `newmtl NAME`, `Kd r g b`
//! (the diffuse colour, linear) and `map_Kd [options] FILE` (its texture; the options, such as
//! `-s` or `-o`, are skipped and the last token is the file). Every other statement is ignored.
//! Every number is checked; nothing here can panic.

use crate::error::MeshProblem;
use std::io::BufRead;

/// One material as a library defines it.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct MtlMaterial {
    pub(crate) name: String,
    /// `Kd`, when given.
    pub(crate) kd: Option<[f32; 3]>,
    /// `map_Kd`'s file, as written.
    pub(crate) map_kd: Option<String>,
}

/// Parses MTL text; `file` (the library as the OBJ names it) goes into errors.
pub(crate) fn parse(file: &str, reader: &mut impl BufRead) -> Result<Vec<MtlMaterial>, MeshProblem> {
    let bad = |line: usize, what: &'static str| MeshProblem::MtlLine { file: file.to_owned(), line, what };
    let mut out: Vec<MtlMaterial> = Vec::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    let io = |e| MeshProblem::Resource {
        kind: "material library",
        uri: file.to_owned(),
        reason: crate::error::ResourceProblem::Io(e),
    };
    while let Some(text) = super::next_line(reader, &mut buf).map_err(io)? {
        line_no += 1;
        let text = std::str::from_utf8(text).map_err(|_| bad(line_no, "a line is not UTF-8"))?;
        let mut tokens = text.split_ascii_whitespace();
        match tokens.next() {
            Some("newmtl") => {
                let name = tokens.collect::<Vec<_>>().join(" ");
                if name.is_empty() {
                    return Err(bad(line_no, "newmtl needs a name"));
                }
                out.push(MtlMaterial { name, ..Default::default() });
            }
            Some("Kd") => {
                let current = out.last_mut().ok_or_else(|| bad(line_no, "Kd before any newmtl"))?;
                let mut kd = [0f32; 3];
                for c in &mut kd {
                    *c = tokens
                        .next()
                        .and_then(|t| t.parse::<f32>().ok())
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(line_no, "Kd needs three finite numbers"))?;
                }
                current.kd = Some(kd);
            }
            Some("map_Kd") => {
                let current = out.last_mut().ok_or_else(|| bad(line_no, "map_Kd before any newmtl"))?;
                let file = tokens.last().ok_or_else(|| bad(line_no, "map_Kd needs a file"))?;
                current.map_kd = Some(file.to_owned());
            }
            _ => {}
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn materials_colours_and_textures() {
        let text = "# a library\nnewmtl red\nKd 1 0 0\nnewmtl cow hide\nKd 0.5 0.5 0.5\nmap_Kd -s 1 1 1 tex/spot.png\nillum 2\n";
        let m = parse("a.mtl", &mut text.as_bytes()).unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].name.as_str(), m[0].kd, m[0].map_kd.as_deref()), ("red", Some([1.0, 0.0, 0.0]), None));
        assert_eq!((m[1].name.as_str(), m[1].map_kd.as_deref()), ("cow hide", Some("tex/spot.png")));
        for (text, what) in [
            ("Kd 1 0 0\n", "Kd before any newmtl"),
            ("newmtl a\nKd 1 x 0\n", "Kd needs three finite numbers"),
            ("newmtl a\nKd 1 inf 0\n", "Kd needs three finite numbers"),
            ("newmtl\n", "newmtl needs a name"),
            ("newmtl a\nmap_Kd\n", "map_Kd needs a file"),
        ] {
            match parse("b.mtl", &mut text.as_bytes()) {
                Err(MeshProblem::MtlLine { what: w, .. }) => assert_eq!(w, what, "{text:?}"),
                other => panic!("{text:?}: {other:?}"),
            }
        }
    }
}
