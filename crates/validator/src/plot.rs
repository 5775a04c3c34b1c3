//! PNG figures of a report's coverage: [`write_figures`].
//!
//! * `reachability_rz.png` — the reachability index over the vertical half-plane: horizontal
//!   distance ρ from the grid centre's vertical axis (the arm base z axis for the default centre)
//!   against height z. Each (radius, tilt) cell of the grid is drawn as its annular sector
//!   `r ± Δr/2`, `ϕ ± Δϕ/2`, coloured by the mean index over the cell's pans; grey is index 0.
//! * `top_view.png` — the nodes of the height slice that holds the chosen height, seen from above,
//!   coloured by index, with the reached annulus `ρ_min … ρ_max` of that slice.
//! * `beta_widths.png` — the histogram of β-range widths.
//!
//! Drawn with plotters' bitmap backend into memory and encoded with the `png` crate (which spares
//! the `image` crate that plotters' own encoder would pull in). Text uses ab_glyph with a subset
//! of DejaVu Sans embedded in the binary (about 21 KB; `assets/LICENSE-DejaVu.txt`), so no system
//! font and no C font stack (font-kit, FreeType, fontconfig) is needed.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::coverage::Coverage;
use crate::error::Error;

/// A figure's drawing function, into an RGB buffer of [`SIZE`].
type Draw<'a> = &'a dyn Fn(&mut [u8]) -> Result<(), String>;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans-subset.ttf");
const FAMILY: &str = "sans-serif";
const SIZE: (u32, u32) = (960, 720);
/// Width of the colour bar beside the index figures (px).
const BAR_WIDTH: u32 = 130;
/// The colour of index 0 (no reachable orientation): the 3D views' too.
const ZERO: RGBColor = {
    let c = graspmap_view::UNREACHABLE;
    RGBColor(c.r, c.g, c.b)
};

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to parse (tested), so this cannot fail.
        let ok = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok();
        debug_assert!(ok, "the embedded font parses");
    });
}

/// Viridis (matplotlib's perceptually uniform map), linear between nine stops; `v` in `[0, 1]`:
/// [`graspmap_view::viridis`], the scale the 3D views share.
pub fn viridis(v: f64) -> RGBColor {
    let c = graspmap_view::viridis(v);
    RGBColor(c.r, c.g, c.b)
}

fn index_colour(v: f64) -> RGBColor {
    if v <= 0.0 { ZERO } else { viridis(v) }
}

/// Writes the three figures into `dir` (created if missing) and returns their paths. `height`
/// (m, arm base frame) picks the slice of the top view; `None` takes the slice with the most
/// nodes with a reachable orientation.
///
/// # Errors
///
/// [`Error::Plot`] naming the file when drawing or writing fails.
pub fn write_figures(
    coverage: &Coverage,
    dir: &Path,
    height: Option<f64>,
) -> Result<Vec<PathBuf>, Error> {
    register_font();
    std::fs::create_dir_all(dir).map_err(|e| Error::Plot {
        path: dir.to_path_buf(),
        reason: e.to_string(),
    })?;
    let figures: [(&str, Draw<'_>); 3] = [
        ("reachability_rz.png", &|buf| draw_rz(coverage, buf)),
        ("top_view.png", &|buf| draw_top(coverage, height, buf)),
        ("beta_widths.png", &|buf| draw_beta(coverage, buf)),
    ];
    let mut out = Vec::new();
    for (name, draw) in figures {
        let path = dir.join(name);
        let fail = |reason: String| Error::Plot {
            path: path.clone(),
            reason,
        };
        let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
        draw(&mut buf).map_err(fail)?;
        encode_png(&path, &buf, SIZE).map_err(fail)?;
        out.push(path);
    }
    Ok(out)
}

fn encode_png(path: &Path, rgb: &[u8], (w, h): (u32, u32)) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
}

fn text(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Draws the colour bar of the index into `area`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(70)
        .margin_right(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .disable_y_mesh()
        .y_labels(6)
        .y_label_formatter(&|v| format!("{v:.1}"))
        .y_desc("reachability index")
        .label_style(text(14))
        .axis_desc_style(text(14))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 100;
    chart
        .draw_series((0..steps).map(|i| {
            let lo = f64::from(i) / f64::from(steps);
            let hi = f64::from(i + 1) / f64::from(steps);
            let colour = if i == 0 { ZERO } else { viridis(hi) };
            Rectangle::new([(0.0, lo), (1.0, hi)], colour.filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The pixel size of the plotting area of an index figure (margins, caption of `caption` px,
/// label areas as the figures use them), measured on a scratch chart with the same layout.
fn plot_area_pixels(caption: u32) -> Result<(u32, u32), String> {
    let mut scratch = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let area = BitMapBackend::with_buffer(&mut scratch, SIZE).into_drawing_area();
    let (main, _) = area.split_horizontally(SIZE.0 - BAR_WIDTH);
    let chart = ChartBuilder::on(&main)
        .margin(20)
        .caption("x", text(caption))
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(|e| e.to_string())?;
    Ok(chart.plotting_area().dim_in_pixel())
}

/// Widens the x range to the right, or the y range about its middle, so that a metre is as many
/// pixels along x as along y in a plotting area of `pixels`.
fn equal_scales(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    pixels: (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let aspect = f64::from(pixels.0.max(1)) / f64::from(pixels.1.max(1));
    let (w, h) = (x1 - x0, y1 - y0);
    if w / h < aspect {
        ((x0, x0 + h * aspect), (y0, y1))
    } else {
        let grow = (w / aspect - h) / 2.0;
        ((x0, x1), (y0 - grow, y1 + grow))
    }
}

fn draw_rz(c: &Coverage, buf: &mut [u8]) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (main, bar) = root.split_horizontally(SIZE.0 - BAR_WIDTH);
    let g = &c.grid;
    let (n_tilt, n_pan) = (g.tilt_count() as usize, g.pan_count().max(1) as usize);
    // Mean index per (radius, tilt) cell, over the pans.
    let mut cells = vec![(0.0f64, 0u32); g.r_count() as usize * n_tilt];
    for v in &c.node_values {
        let cell = &mut cells[v.i_r as usize * n_tilt + v.i_tilt as usize];
        cell.0 += v.index;
        cell.1 += 1;
    }
    let dr = g.r_step;
    let dphi = g.tilt_step_deg.to_radians();
    let r_outer = g.r_max + dr / 2.0;
    let (phi_lo, phi_hi) = (
        (g.tilt_min_deg.to_radians() - dphi / 2.0).max(-std::f64::consts::FRAC_PI_2),
        (g.tilt_max_deg.to_radians() + dphi / 2.0).min(std::f64::consts::FRAC_PI_2),
    );
    let z0 = g.centre[2];
    let z_lo = z0 + r_outer * phi_lo.sin().min(0.0);
    let z_hi = z0 + r_outer * phi_hi.sin().max(0.0);
    let ((x0, x1), (y0, y1)) = equal_scales(
        (0.0, r_outer * 1.02),
        (z_lo - 0.02, z_hi + 0.02),
        plot_area_pixels(22)?,
    );
    let mut chart = ChartBuilder::on(&main)
        .margin(20)
        .caption(
            format!(
                "Reachability index over (ρ, z), mean over {n_pan} pan{}",
                if n_pan == 1 { "" } else { "s" }
            ),
            text(22),
        )
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("ρ, horizontal distance from the base z axis (m)")
        .y_desc("z (m)")
        .label_style(text(14))
        .axis_desc_style(text(16))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(|e| e.to_string())?;
    let cells = &cells;
    let sectors = (0..g.r_count() as usize).flat_map(move |i_r| {
        (0..n_tilt).filter_map(move |i_t| {
            let (sum, n) = cells[i_r * n_tilt + i_t];
            if n == 0 {
                return None;
            }
            let r = g.r_min + i_r as f64 * dr;
            let phi = g.tilt_min_deg.to_radians() + i_t as f64 * dphi;
            let (r0, r1) = ((r - dr / 2.0).max(0.0), r + dr / 2.0);
            let (p0, p1) = (
                (phi - dphi / 2.0).max(-std::f64::consts::FRAC_PI_2),
                (phi + dphi / 2.0).min(std::f64::consts::FRAC_PI_2),
            );
            let k = 8;
            let arc = |rad: f64, rev: bool| -> Vec<(f64, f64)> {
                let mut pts: Vec<(f64, f64)> = (0..=k)
                    .map(|s| {
                        let a = p0 + (p1 - p0) * f64::from(s) / f64::from(k);
                        (rad * a.cos(), z0 + rad * a.sin())
                    })
                    .collect();
                if rev {
                    pts.reverse();
                }
                pts
            };
            let mut pts = arc(r0, false);
            pts.extend(arc(r1, true));
            Some(Polygon::new(pts, index_colour(sum / f64::from(n)).filled()))
        })
    });
    chart.draw_series(sectors).map_err(|e| e.to_string())?;
    colour_bar(&bar)?;
    root.present().map_err(|e| e.to_string())
}

fn draw_top(c: &Coverage, height: Option<f64>, buf: &mut [u8]) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (main, bar) = root.split_horizontally(SIZE.0 - BAR_WIDTH);
    let g = &c.grid;
    let h = c.slice_height;
    let slice = match height {
        Some(z) => c
            .slices
            .iter()
            .find(|s| z >= s.z_min && z < s.z_max)
            .cloned(),
        None => c
            .slices
            .iter()
            .max_by_key(|s| {
                (
                    s.nodes_reachable,
                    std::cmp::Reverse((s.z.abs() * 1e6) as i64),
                )
            })
            .cloned(),
    };
    let z = slice
        .as_ref()
        .map_or(height.unwrap_or(g.centre[2]), |s| s.z);
    let extent = (g.r_max + g.r_step) * 1.05;
    let (cx, cy) = (g.centre[0], g.centre[1]);
    let (w_px, h_px) = plot_area_pixels(20)?;
    let ((x0, x1), (y0, y1)) = equal_scales(
        (cx - extent, cx + extent),
        (cy - extent, cy + extent),
        (w_px, h_px),
    );
    let ey = (y1 - y0) / 2.0;
    let title = match &slice {
        Some(s) => format!(
            "Top view at z = {:.3} m (slice {:.3} … {:.3} m): {} nodes, {} reached",
            s.z, s.z_min, s.z_max, s.nodes, s.nodes_reachable
        ),
        None => format!("Top view at z = {z:.3} m: no node within ±{:.3} m", h / 2.0),
    };
    let mut chart = ChartBuilder::on(&main)
        .margin(20)
        .caption(title, text(20))
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(text(14))
        .axis_desc_style(text(16))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(|e| e.to_string())?;
    if let Some(s) = &slice {
        let members: Vec<_> = c
            .node_values
            .iter()
            .filter(|v| v.position[2] >= s.z_min && v.position[2] < s.z_max)
            .collect();
        // Marker radius: a third of the radius step, in pixels.
        let px = (g.r_step / (2.0 * ey) * f64::from(h_px) / 3.0).clamp(2.0, 14.0) as i32;
        chart
            .draw_series(members.iter().map(|v| {
                Circle::new(
                    (v.position[0], v.position[1]),
                    px,
                    index_colour(v.index).filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
        for (rho, label) in [
            (s.r_min_reached, "reached ρ min"),
            (s.r_max_reached, "reached ρ max"),
        ] {
            if let Some(rho) = rho {
                let circle: Vec<(f64, f64)> = (0..=180)
                    .map(|i| {
                        let a = f64::from(i) / 180.0 * std::f64::consts::TAU;
                        (rho * a.cos(), rho * a.sin())
                    })
                    .collect();
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        circle,
                        RED.stroke_width(2),
                    )))
                    .map_err(|e| e.to_string())?
                    .label(format!("{label} {rho:.3} m"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(text(14))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    colour_bar(&bar)?;
    root.present().map_err(|e| e.to_string())
}

fn draw_beta(c: &Coverage, buf: &mut [u8]) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let w = &c.beta_widths;
    let step = w.beta_step_deg.unwrap_or(0.0);
    let max_count = w
        .histogram
        .iter()
        .map(|b| b.count)
        .max()
        .unwrap_or(0)
        .max(1);
    let n = w.histogram.len().max(1);
    let title = match w.beta_step_deg {
        Some(_) => format!(
            "β-range widths: {} runs over {} of {} (node, α) pairs",
            w.runs, w.alphas_with_runs, w.alphas_total
        ),
        None => "β-range widths: none (uniform orientation scheme)".to_owned(),
    };
    let mut chart = ChartBuilder::on(&root)
        .margin(20)
        .caption(title, text(20))
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.5..(n as f64 + 0.5), 0.0..(max_count as f64 * 1.08))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n.min(18))
        .x_label_formatter(&|v| format!("{:.0}°", v.round() * step))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_desc("width of the run of feasible β (samples × Δβ)")
        .y_desc("runs")
        .label_style(text(14))
        .axis_desc_style(text(16))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(w.histogram.iter().map(|b| {
            let x = f64::from(b.run_length);
            Rectangle::new(
                [(x - 0.4, 0.0), (x + 0.4, b.count as f64)],
                viridis(0.35).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_parses() {
        assert!(plotters::style::register_font("graspmap-test", FontStyle::Normal, FONT).is_ok());
    }

    #[test]
    fn equal_scales_give_as_many_pixels_per_metre_on_both_axes() {
        for (xr, yr, px) in [
            ((0.0, 1.0), (-0.5, 0.5), (800, 400)),
            ((-2.0, 2.0), (0.0, 1.0), (300, 600)),
        ] {
            let ((x0, x1), (y0, y1)) = equal_scales(xr, yr, px);
            let (sx, sy) = (f64::from(px.0) / (x1 - x0), f64::from(px.1) / (y1 - y0));
            assert!((sx - sy).abs() < 1e-9 * sx, "{sx} {sy}");
            // Ranges only grow.
            assert!(x0 <= xr.0 && x1 >= xr.1 && y0 <= yr.0 && y1 >= yr.1);
        }
    }

    #[test]
    fn viridis_ends_and_middle() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(0.5), RGBColor(33, 144, 141));
        assert_eq!(viridis(-1.0), viridis(0.0));
        assert_eq!(index_colour(0.0), ZERO);
    }
}
