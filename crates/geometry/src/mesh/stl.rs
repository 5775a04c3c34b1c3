//! STL, binary and ASCII.

use nalgebra::Vector3;

use super::{Builder, ParseFailure, TriMesh, number};

pub(crate) fn parse(bytes: &[u8]) -> Result<TriMesh, ParseFailure> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            return Ok(binary(bytes, n));
        }
    }
    let starts_solid = bytes
        .iter()
        .skip_while(|b| b.is_ascii_whitespace())
        .take(5)
        .copied()
        .eq(*b"solid");
    if starts_solid {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| ParseFailure::new("starts with `solid` but is not ASCII text"))?;
        return ascii(text);
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        return Err(ParseFailure::new(format!(
            "binary STL header says {n} triangles ({} bytes) but the file has {} bytes",
            84 + 50 * n,
            bytes.len()
        )));
    }
    Err(ParseFailure::new(format!(
        "{} bytes: too short for a binary STL and not an ASCII one",
        bytes.len()
    )))
}

fn binary(bytes: &[u8], n: usize) -> TriMesh {
    let mut b = Builder::default();
    let f =
        |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64;
    for t in 0..n {
        let base = 84 + 50 * t + 12; // skip the normal
        let mut ids = [0u32; 3];
        for (k, id) in ids.iter_mut().enumerate() {
            let o = base + 12 * k;
            let p = Vector3::new(f(o), f(o + 4), f(o + 8));
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                // A NaN corner leaves the triangle out rather than the hull
                // undefined; it cannot be a point of the body.
                ids = [0, 0, 0];
                break;
            }
            *id = b.vertex(p);
        }
        b.triangle(ids[0], ids[1], ids[2]);
    }
    b.finish()
}

fn ascii(text: &str) -> Result<TriMesh, ParseFailure> {
    let mut b = Builder::default();
    let mut lp: Vec<u32> = Vec::new();
    let mut in_loop = false;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let mut tok = line.split_whitespace();
        match tok.next() {
            Some("outer") => {
                if in_loop {
                    return Err(ParseFailure::at(ln, "`outer loop` inside a loop"));
                }
                in_loop = true;
                lp.clear();
            }
            Some("vertex") => {
                if !in_loop {
                    return Err(ParseFailure::at(ln, "`vertex` outside `outer loop`"));
                }
                let mut c = [0.0; 3];
                for v in &mut c {
                    let t = tok
                        .next()
                        .ok_or_else(|| ParseFailure::at(ln, "`vertex` needs three numbers"))?;
                    *v = number(t, ln)?;
                }
                lp.push(b.vertex(Vector3::new(c[0], c[1], c[2])));
            }
            Some("endloop") => {
                if !in_loop {
                    return Err(ParseFailure::at(ln, "`endloop` without `outer loop`"));
                }
                if lp.len() < 3 {
                    return Err(ParseFailure::at(
                        ln,
                        format!("a facet loop with {} vertices", lp.len()),
                    ));
                }
                b.polygon(&lp);
                in_loop = false;
            }
            Some("solid" | "facet" | "endfacet" | "endsolid") | None => {}
            Some(other) => {
                return Err(ParseFailure::at(
                    ln,
                    format!("unexpected `{other}` in an ASCII STL"),
                ));
            }
        }
    }
    if in_loop {
        return Err(ParseFailure::new("the file ends inside a facet loop"));
    }
    Ok(b.finish())
}
