//! A map's files: the YAML fields, the PGM and PNG images, and how a pixel becomes a cell
//! (nav2's rules, the module doc of [`super`]).

use std::path::Path;

use super::{Cell, MAX_CELLS, MapInfo, MapMode, invalid};
use crate::error::SceneError;

/// An image decoded to 8-bit channels: 1 (grey), 2 (grey, alpha), 3 (RGB) or 4 (RGBA).
#[derive(Debug)]
pub(super) struct Image {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) channels: usize,
    pub(super) data: Vec<u8>,
}

/// A cell from pixel `i` by nav2's rules (see the module doc).
pub(super) fn classify(image: &Image, i: usize, info: &MapInfo) -> Cell {
    let px = &image.data[i * image.channels..(i + 1) * image.channels];
    let has_alpha = matches!(image.channels, 2 | 4);
    let colours = if has_alpha { &px[..px.len() - 1] } else { px };
    let alpha = if has_alpha { px[px.len() - 1] } else { 255 };
    let mut sum: f64 = colours.iter().map(|&c| f64::from(c)).sum();
    let mut count = colours.len() as f64;
    if info.mode == MapMode::Trinary && has_alpha {
        // nav2 averages the opacity in with the colours in trinary mode.
        sum += f64::from(alpha);
        count += 1.0;
    }
    let shade = sum / count / 255.0;
    let occ = if info.negate { shade } else { 1.0 - shade };
    match info.mode {
        MapMode::Trinary | MapMode::Scale => {
            if info.mode == MapMode::Scale && alpha != 255 {
                Cell::Unknown
            } else if info.occupied_thresh < occ {
                Cell::Occupied
            } else if occ < info.free_thresh {
                Cell::Free
            } else if info.mode == MapMode::Trinary {
                Cell::Unknown
            } else {
                // A cost below 100: not an obstacle.
                Cell::Free
            }
        }
        MapMode::Raw => {
            let value = (shade * 255.0).round();
            if value == 100.0 {
                Cell::Occupied
            } else if (0.0..100.0).contains(&value) {
                Cell::Free
            } else {
                Cell::Unknown
            }
        }
    }
}

pub(super) fn decode_image(bytes: &[u8], path: &Path) -> Result<Image, SceneError> {
    let bad = |problem: String| invalid(path, "image", problem);
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return decode_pgm(bytes).map_err(bad);
    }
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        return decode_png(bytes).map_err(bad);
    }
    Err(bad(
        "not a PGM (P2 or P5) or PNG image; convert it to one of those".into(),
    ))
}

pub(super) fn decode_pgm(bytes: &[u8]) -> Result<Image, String> {
    let binary = bytes.starts_with(b"P5");
    // The header: magic, width, height, maxval, separated by whitespace, comments after `#`.
    let mut pos = 2;
    let mut fields = [0usize; 3];
    for field in &mut fields {
        loop {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if pos < bytes.len() && bytes[pos] == b'#' {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
                continue;
            }
            break;
        }
        let start = pos;
        while pos < bytes.len() && bytes[pos].is_ascii_digit() {
            pos += 1;
        }
        *field = std::str::from_utf8(&bytes[start..pos])
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or("a PGM header that is not width, height and maxval")?;
    }
    let [width, height, maxval] = fields;
    if width == 0 || height == 0 {
        return Err(format!("a PGM of {width} × {height} pixels"));
    }
    if !(1..=65535).contains(&maxval) {
        return Err(format!("a PGM maxval of {maxval}, not 1 to 65535"));
    }
    let n = width
        .checked_mul(height)
        .filter(|&n| n <= MAX_CELLS)
        .ok_or_else(|| format!("{width} × {height} pixels: more than {MAX_CELLS} cells"))?;
    let scale = |v: usize| -> u8 { ((v * 255 + maxval / 2) / maxval).min(255) as u8 };
    let mut data = Vec::with_capacity(n);
    if binary {
        // One whitespace byte after maxval, then the samples.
        let start = pos + 1;
        let wide = maxval > 255;
        let need = n * if wide { 2 } else { 1 };
        let body = bytes.get(start..start + need).ok_or_else(|| {
            format!(
                "truncated: {width} × {height} pixels need {need} bytes, the file has {}",
                bytes.len().saturating_sub(start)
            )
        })?;
        if wide {
            data.extend(
                body.chunks_exact(2)
                    .map(|b| scale(usize::from(u16::from_be_bytes([b[0], b[1]])))),
            );
        } else {
            data.extend(body.iter().map(|&b| scale(usize::from(b))));
        }
    } else {
        let text =
            std::str::from_utf8(&bytes[pos..]).map_err(|_| "a P2 PGM that is not ASCII text")?;
        for word in text.split_ascii_whitespace().take(n) {
            let v: usize = word
                .parse()
                .map_err(|_| format!("a P2 sample {word:?} that is not a number"))?;
            if v > maxval {
                return Err(format!("a P2 sample {v} above maxval {maxval}"));
            }
            data.push(scale(v));
        }
        if data.len() < n {
            return Err(format!(
                "truncated: {width} × {height} pixels, {} samples",
                data.len()
            ));
        }
    }
    Ok(Image {
        width,
        height,
        channels: 1,
        data,
    })
}

pub(super) fn decode_png(bytes: &[u8]) -> Result<Image, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|e| format!("PNG: {e}"))?;
    let (width, height) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    if width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
        return Err(format!(
            "{width} × {height} pixels: more than {MAX_CELLS} cells"
        ));
    }
    let size = reader
        .output_buffer_size()
        .ok_or("PNG: the image is too large")?;
    let mut data = vec![0; size];
    let frame = reader
        .next_frame(&mut data)
        .map_err(|e| format!("PNG: {e}"))?;
    data.truncate(frame.buffer_size());
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("PNG: a palette the decoder did not expand".into()),
    };
    if frame.bit_depth != png::BitDepth::Eight {
        return Err(format!("PNG: {:?} bits per sample", frame.bit_depth));
    }
    // Rows may be padded: keep each row's pixels.
    let row = frame.line_size;
    let mut packed = Vec::with_capacity(width * height * channels);
    for r in 0..height {
        packed.extend_from_slice(&data[r * row..r * row + width * channels]);
    }
    Ok(Image {
        width,
        height,
        channels,
        data: packed,
    })
}

/// A `key: value` of the YAML file: a number, a string or a flow sequence of numbers.
pub(super) fn parse_yaml(text: &str, path: &Path) -> Result<MapInfo, SceneError> {
    let mut fields: Vec<(String, String, usize)> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = strip_comment(line);
        if line.trim().is_empty() || line.trim() == "---" {
            continue;
        }
        if line.starts_with(' ') || line.starts_with('\t') {
            return Err(invalid(
                path,
                &format!("line {}", n + 1),
                "a nested value; a map's YAML is one level of `key: value`",
            ));
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(invalid(
                path,
                &format!("line {}", n + 1),
                "not `key: value`",
            ));
        };
        let key = key.trim().to_owned();
        if fields.iter().any(|(k, _, _)| *k == key) {
            return Err(invalid(path, &key, format!("given twice (line {})", n + 1)));
        }
        fields.push((key, value.trim().to_owned(), n + 1));
    }
    let get = |key: &str| {
        fields
            .iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, _)| v.as_str())
    };
    let need = |key: &str| get(key).ok_or_else(|| invalid(path, key, "missing"));
    let number = |key: &str| -> Result<f64, SceneError> {
        let v = need(key)?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| invalid(path, key, format!("{v:?} is not a finite number")))
    };
    let image = unquote(need("image")?);
    if image.is_empty() {
        return Err(invalid(path, "image", "empty"));
    }
    let image = path.parent().unwrap_or(Path::new(".")).join(image);
    let resolution = number("resolution")?;
    if resolution <= 0.0 {
        return Err(invalid(
            path,
            "resolution",
            format!("{resolution} m: must be > 0"),
        ));
    }
    let origin_text = need("origin")?;
    let origin: Vec<f64> = origin_text
        .strip_prefix('[')
        .and_then(|s| s.strip_suffix(']'))
        .map(|s| s.split(',').map(|x| x.trim().parse::<f64>()).collect())
        .and_then(|r: Result<Vec<f64>, _>| r.ok())
        .filter(|v| v.len() == 3 && v.iter().all(|x| x.is_finite()))
        .ok_or_else(|| {
            invalid(
                path,
                "origin",
                format!("{origin_text:?} is not [x, y, yaw] (three finite numbers)"),
            )
        })?;
    let negate_text = need("negate")?;
    let negate = match negate_text {
        "0" | "false" | "False" => false,
        "1" | "true" | "True" => true,
        other => {
            return Err(invalid(
                path,
                "negate",
                format!("{other:?}: expected 0 or 1 (or false or true)"),
            ));
        }
    };
    let occupied_thresh = number("occupied_thresh")?;
    let free_thresh = number("free_thresh")?;
    for (key, v) in [
        ("occupied_thresh", occupied_thresh),
        ("free_thresh", free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(invalid(path, key, format!("{v}: must be in [0, 1]")));
        }
    }
    if free_thresh >= occupied_thresh {
        return Err(invalid(
            path,
            "free_thresh",
            format!("{free_thresh}: must be below occupied_thresh ({occupied_thresh})"),
        ));
    }
    let mode = match get("mode").map(unquote) {
        None | Some("trinary") => MapMode::Trinary,
        Some("scale") => MapMode::Scale,
        Some("raw") => MapMode::Raw,
        Some(other) => {
            return Err(invalid(
                path,
                "mode",
                format!("{other:?}: expected trinary, scale or raw"),
            ));
        }
    };
    Ok(MapInfo {
        image,
        resolution,
        origin: [origin[0], origin[1], origin[2]],
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// The line without a `#` comment outside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, ch) in line.char_indices() {
        match (quote, ch) {
            (None, '"' | '\'') => quote = Some(ch),
            (Some(q), c) if c == q => quote = None,
            (None, '#') => return &line[..i],
            _ => {}
        }
    }
    line
}

fn unquote(v: &str) -> &str {
    let v = v.trim();
    for q in ['"', '\''] {
        if let Some(inner) = v.strip_prefix(q).and_then(|s| s.strip_suffix(q)) {
            return inner;
        }
    }
    v
}
