//! Wavefront OBJ: `v` and `f`.

use nalgebra::Vector3;

use super::{Builder, ParseFailure, TriMesh, number};

pub(crate) fn parse(text: &str) -> Result<TriMesh, ParseFailure> {
    let mut b = Builder::default();
    // File vertex number (0-based) -> merged id.
    let mut ids: Vec<u32> = Vec::new();
    let mut face: Vec<u32> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let line = line.split('#').next().unwrap_or("");
        let mut tok = line.split_whitespace();
        match tok.next() {
            Some("v") => {
                let mut c = [0.0; 3];
                for v in &mut c {
                    let t = tok
                        .next()
                        .ok_or_else(|| ParseFailure::at(ln, "`v` needs three numbers"))?;
                    *v = number(t, ln)?;
                }
                // An optional w divides (homogeneous coordinates).
                if let Some(w) = tok.next() {
                    let w = number(w, ln)?;
                    if w == 0.0 {
                        return Err(ParseFailure::at(ln, "vertex weight w is 0"));
                    }
                    c = c.map(|x| x / w);
                }
                ids.push(b.vertex(Vector3::new(c[0], c[1], c[2])));
            }
            Some("f") => {
                face.clear();
                for t in tok {
                    let first = t.split('/').next().unwrap_or("");
                    let k: i64 = first.parse().map_err(|_| {
                        ParseFailure::at(ln, format!("`{t}` is not a face vertex index"))
                    })?;
                    let n = ids.len() as i64;
                    let idx = if k > 0 { k - 1 } else { n + k };
                    if k == 0 || idx < 0 || idx >= n {
                        return Err(ParseFailure::at(
                            ln,
                            format!(
                                "face vertex index {k} is out of range (1 to {n}, or -1 to -{n})"
                            ),
                        ));
                    }
                    face.push(ids[idx as usize]);
                }
                if face.len() < 3 {
                    return Err(ParseFailure::at(
                        ln,
                        format!("a face needs three vertices, has {}", face.len()),
                    ));
                }
                b.polygon(&face);
            }
            _ => {}
        }
    }
    Ok(b.finish())
}
