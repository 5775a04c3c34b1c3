//! Occupancy maps as a scene's floor plan: the map a robot's navigation stack was built from
//! (ROS `map_server` / nav2: a YAML file naming a PGM or PNG image), read by nav2's rules, and
//! the checks of a footprint and of the drive grid's cells against it.
//!
//! # The format (`docs/scene-format.md`, "A map")
//! The YAML file gives `image` (relative to the YAML file), `resolution` (m per cell), `origin`
//! (`[x, y, yaw]`: the pose of the image's lower-left corner in the world, yaw counter-clockwise),
//! `negate` (0 or 1, or a boolean), `occupied_thresh`, `free_thresh` and optionally `mode`
//! (`trinary`, the default, `scale` or `raw`). Row 0 of the image is its top, the far edge in
//! the map's y. A pixel's shade is the mean of its colour channels in [0, 1] (in `trinary`
//! mode with the opacity among them, as nav2 does), and its occupancy `occ` is `1 − shade`
//! (`shade` with `negate`):
//!
//! * `trinary`: occupied when `occ > occupied_thresh`, free when `occ < free_thresh`, else
//!   unknown;
//! * `scale`: unknown when the pixel is not opaque; otherwise as `trinary` but that the cells
//!   between the thresholds get a cost below 100 and count as free (nav2's static layer with its
//!   default lethal threshold);
//! * `raw`: the value `round(255 · shade)` itself: 100 occupied, 0 to 99 free, anything else
//!   unknown.
//!
//! Unknown cells, and everything outside the image, count as occupied unless the scene says
//! `unknown = "free"`.
//!
//! # The checks
//! A footprint polygon is clear when no blocked cell's square meets it (exactly: each blocked
//! square in its bounding box is tested by the separating axis theorem). Most footprints are far
//! from every wall: the map keeps, per cell, the distance from its centre to the nearest blocked
//! cell's centre (an exact Euclidean distance transform, Felzenszwalb and Huttenlocher's, built
//! once when the map is read), which clears them without looking at a cell. Memory: one byte and
//! one `f32` per cell (5 bytes: 0.8 MB for 400 × 400 cells, 80 MB for 4,000 × 4,000).

use std::path::{Path, PathBuf};

use nalgebra::Vector2;

use crate::error::{Error, SceneError};
use crate::geometry::{cell_square, convex_distance};

mod field;
mod file;

use field::distance_field;
use file::{Image, classify, decode_image, parse_yaml};

/// The largest map the reader accepts (cells): 20,000 × 20,000 (1 km at 5 cm), 2 GB of memory.
pub const MAX_CELLS: usize = 400_000_000;

/// A polygon closer than this (m) to a blocked cell meets it: the rounding of the map's frame
/// must not make a touching footprint clear.
const CONTACT_SLACK: f64 = 1e-9;

/// What a map cell holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Known free.
    Free,
    /// Occupied: a wall, furniture.
    Occupied,
    /// Not known (not seen when the map was made).
    Unknown,
}

/// How a map's image values become cells (the YAML file's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapMode {
    /// Occupied, free or unknown by the thresholds (the default).
    Trinary,
    /// As trinary, but the cells between the thresholds are free with a cost; transparent
    /// pixels unknown.
    Scale,
    /// The pixel values are the occupancy values (0 to 100, anything else unknown).
    Raw,
}

/// What the unknown cells (and the world outside the image) are for the base.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UnknownCells {
    /// Obstacles (the default): the base never stands or drives where the map has not seen.
    #[default]
    Occupied,
    /// Free.
    Free,
}

/// The YAML file's fields.
#[derive(Clone, Debug, PartialEq)]
pub struct MapInfo {
    /// The image file (resolved against the YAML file's directory).
    pub image: PathBuf,
    /// Cell size (m).
    pub resolution: f64,
    /// The image's lower-left corner in the world: x (m), y (m), yaw (rad, counter-clockwise).
    pub origin: [f64; 3],
    /// Whether white is occupied and black free.
    pub negate: bool,
    /// Occupancy above which a cell is occupied, in [0, 1].
    pub occupied_thresh: f64,
    /// Occupancy below which a cell is free, in [0, 1].
    pub free_thresh: f64,
    /// How the image values become cells.
    pub mode: MapMode,
}

/// An occupancy map: cells on a grid in the world's floor plane, with the distance field that
/// makes the footprint check fast (see the module doc).
#[derive(Clone, Debug)]
pub struct OccupancyMap {
    source: Option<PathBuf>,
    info: MapInfo,
    width: usize,
    height: usize,
    /// Row 0 is the bottom row (the image's last), at the origin's y.
    cells: Vec<Cell>,
    unknown: UnknownCells,
    /// Per cell, the distance (m) from its centre to the nearest blocked cell's centre
    /// (infinite without one).
    field: Vec<f32>,
    sin_cos: (f64, f64),
}

fn invalid(path: &Path, field: &str, problem: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        path: Some(path.to_path_buf()),
        field: field.into(),
        problem: problem.into(),
    }
}

impl OccupancyMap {
    /// Reads a map: its YAML file and the image it names (PGM, `P2` or `P5`, or PNG).
    ///
    /// # Errors
    ///
    /// An [`Error`] of kind [`ErrorKind::Scene`](crate::ErrorKind::Scene) naming the file and the
    /// field: a file that cannot be read, a missing or malformed field, a resolution ≤ 0,
    /// thresholds outside [0, 1] or not `free_thresh < occupied_thresh`, an unknown `mode`, an
    /// image that is not a PGM or PNG, is truncated, or is larger than [`MAX_CELLS`].
    pub fn load(yaml: impl AsRef<Path>, unknown: UnknownCells) -> Result<OccupancyMap, Error> {
        Ok(OccupancyMap::read(yaml.as_ref(), unknown)?)
    }

    pub(crate) fn read(yaml: &Path, unknown: UnknownCells) -> Result<OccupancyMap, SceneError> {
        let text = std::fs::read_to_string(yaml).map_err(|source| SceneError::Io {
            path: yaml.to_path_buf(),
            source,
        })?;
        let info = parse_yaml(&text, yaml)?;
        let bytes = std::fs::read(&info.image).map_err(|source| SceneError::Io {
            path: info.image.clone(),
            source,
        })?;
        let image = decode_image(&bytes, &info.image)?;
        let mut map = OccupancyMap::from_image(&image, info, unknown)
            .map_err(|problem| invalid(yaml, "image", problem))?;
        map.source = Some(yaml.to_path_buf());
        Ok(map)
    }

    /// A map from cells given row by row from the **top** (as an image is stored), `width` per
    /// row, with the YAML fields of `info` but its `image`, `negate`, thresholds and `mode`
    /// (the cells are already classified).
    ///
    /// ```
    /// use graspmap_query::map::{Cell, MapInfo, MapMode, OccupancyMap, UnknownCells};
    /// let info = MapInfo {
    ///     image: "room.pgm".into(), resolution: 0.5, origin: [-1.0, -1.0, 0.0], negate: false,
    ///     occupied_thresh: 0.65, free_thresh: 0.196, mode: MapMode::Trinary,
    /// };
    /// use Cell::{Free as F, Occupied as O};
    /// // 4 × 4 cells of 0.5 m from (-1, -1): a wall along the top row.
    /// let cells = [O, O, O, O, F, F, F, F, F, F, F, F, F, F, F, F];
    /// let map = OccupancyMap::from_cells(&cells, 4, info, UnknownCells::Occupied).unwrap();
    /// assert_eq!(map.cell_at(-0.9, 0.9), Some(Cell::Occupied));
    /// assert_eq!(map.cell_at(-0.9, -0.9), Some(Cell::Free));
    /// assert_eq!(map.cell_at(2.0, 0.0), None);
    /// assert!(map.blocked_at(2.0, 0.0)); // outside: unknown, so an obstacle
    /// // From the centre of the bottom-left cell to that of the nearest wall cell: 1.5 m.
    /// assert!((map.clearance_at(-0.75, -0.75) - 1.5).abs() < 1e-6);
    /// ```
    ///
    /// # Errors
    ///
    /// A message when the cells do not fill whole rows, or the resolution or origin are not
    /// finite and positive.
    pub fn from_cells(
        cells: &[Cell],
        width: usize,
        info: MapInfo,
        unknown: UnknownCells,
    ) -> Result<OccupancyMap, String> {
        if width == 0 || cells.is_empty() || !cells.len().is_multiple_of(width) {
            return Err(format!("{} cells do not make rows of {width}", cells.len()));
        }
        if !(info.resolution.is_finite() && info.resolution > 0.0) {
            return Err("resolution must be a finite number > 0".into());
        }
        if !info.origin.iter().all(|v| v.is_finite()) {
            return Err("origin must be finite".into());
        }
        let height = cells.len() / width;
        // Flip: row 0 at the bottom.
        let mut flipped = Vec::with_capacity(cells.len());
        for row in (0..height).rev() {
            flipped.extend_from_slice(&cells[row * width..(row + 1) * width]);
        }
        let sin_cos = info.origin[2].sin_cos();
        let mut map = OccupancyMap {
            source: None,
            info,
            width,
            height,
            cells: flipped,
            unknown,
            field: Vec::new(),
            sin_cos,
        };
        map.field = distance_field(&map);
        Ok(map)
    }

    fn from_image(
        image: &Image,
        info: MapInfo,
        unknown: UnknownCells,
    ) -> Result<OccupancyMap, String> {
        let cells: Vec<Cell> = (0..image.width * image.height)
            .map(|i| classify(image, i, &info))
            .collect();
        OccupancyMap::from_cells(&cells, image.width, info, unknown)
    }

    /// The YAML file the map was read from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// The YAML file's fields.
    pub fn info(&self) -> &MapInfo {
        &self.info
    }

    /// Cells per row and rows.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// What unknown cells are for the base.
    pub fn unknown_cells(&self) -> UnknownCells {
        self.unknown
    }

    /// The memory the map holds (bytes): its cells and its distance field.
    pub fn memory_bytes(&self) -> usize {
        self.cells.len() * std::mem::size_of::<Cell>()
            + self.field.len() * std::mem::size_of::<f32>()
    }

    /// The point (m, world) in the map's own frame, in cells from the origin.
    fn local(&self, x: f64, y: f64) -> Vector2<f64> {
        let (s, c) = self.sin_cos;
        let (dx, dy) = (x - self.info.origin[0], y - self.info.origin[1]);
        Vector2::new(c * dx + s * dy, -s * dx + c * dy) / self.info.resolution
    }

    fn index(&self, u: Vector2<f64>) -> Option<usize> {
        if u.x < 0.0 || u.y < 0.0 {
            return None;
        }
        let (i, j) = (u.x as usize, u.y as usize);
        (i < self.width && j < self.height).then_some(j * self.width + i)
    }

    /// The cell holding world point `(x, y)` (m); `None` outside the map.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<Cell> {
        self.index(self.local(x, y)).map(|k| self.cells[k])
    }

    fn blocks(&self, cell: Cell) -> bool {
        match cell {
            Cell::Free => false,
            Cell::Occupied => true,
            Cell::Unknown => self.unknown == UnknownCells::Occupied,
        }
    }

    /// Whether cell `(i, j)` of the map's grid (column `i` and row `j` from its origin, rows
    /// upward) blocks the base, and the distance field there (m): what a search over the map's
    /// own cells reads without a world point.
    pub(crate) fn grid_cell(&self, i: usize, j: usize) -> (bool, f32) {
        let k = j * self.width + i;
        (self.blocks(self.cells[k]), self.field[k])
    }

    /// Cell `(i, j)` of the map's grid (column `i` and row `j` from its origin, rows upward).
    ///
    /// # Panics
    ///
    /// Outside the grid ([`OccupancyMap::size`]).
    pub fn cell(&self, i: usize, j: usize) -> Cell {
        assert!(
            i < self.width && j < self.height,
            "cell ({i}, {j}) is outside the map"
        );
        self.cells[j * self.width + i]
    }

    /// Whether the base may not stand on world point `(x, y)` (m): an occupied cell, or an
    /// unknown one or outside the map unless unknown cells are free.
    pub fn blocked_at(&self, x: f64, y: f64) -> bool {
        self.cell_at(x, y)
            .map_or(self.unknown == UnknownCells::Occupied, |c| self.blocks(c))
    }

    /// The distance field at world point `(x, y)`: the distance (m) from the centre of the cell
    /// holding it to the nearest blocked cell's centre; 0 outside the map when that counts as
    /// blocked, infinite without any blocked cell.
    pub fn clearance_at(&self, x: f64, y: f64) -> f64 {
        match self.index(self.local(x, y)) {
            Some(k) => f64::from(self.field[k]),
            None if self.unknown == UnknownCells::Occupied => 0.0,
            None => f64::INFINITY,
        }
    }

    /// A lower bound (m) of the distance from world point `p` to every blocked cell's square
    /// (and to the world outside the map when it blocks).
    pub(crate) fn point_clearance(&self, p: Vector2<f64>) -> f64 {
        let u = self.local(p.x, p.y);
        let Some(k) = self.index(u) else {
            return if self.unknown == UnknownCells::Occupied {
                0.0
            } else {
                f64::INFINITY
            };
        };
        // From `p` to its cell's centre at most h, from the nearest blocked centre to its square
        // at most h (h: half a cell's diagonal).
        let h = std::f64::consts::FRAC_1_SQRT_2 * self.info.resolution;
        let mut d = f64::from(self.field[k]) - 2.0 * h;
        if self.unknown == UnknownCells::Occupied {
            let res = self.info.resolution;
            let edge =
                u.x.min(u.y)
                    .min(self.width as f64 - u.x)
                    .min(self.height as f64 - u.y)
                    * res;
            d = d.min(edge);
        }
        d.max(0.0)
    }

    /// Whether the convex polygon `poly` (world, m) meets no blocked cell (nor, when it blocks,
    /// the world outside the map). Touching counts as meeting.
    pub(crate) fn polygon_clear(&self, poly: &[Vector2<f64>]) -> bool {
        self.polygon_distance(poly, 0.0).is_none()
    }

    /// The distance (m) from the convex polygon `poly` (world) to the nearest blocked cell (or
    /// the outside of the map when it blocks), if one lies within `limit` (m) of it; 0 when they
    /// meet.
    pub(crate) fn polygon_distance(&self, poly: &[Vector2<f64>], limit: f64) -> Option<f64> {
        let res = self.info.resolution;
        let local: Vec<Vector2<f64>> = poly.iter().map(|p| self.local(p.x, p.y) * res).collect();
        let centre = local.iter().sum::<Vector2<f64>>() / local.len() as f64;
        let radius = local
            .iter()
            .map(|p| (p - centre).norm())
            .fold(0.0, f64::max);
        // The field clears most polygons at once.
        let world_centre = poly.iter().sum::<Vector2<f64>>() / poly.len() as f64;
        if self.point_clearance(world_centre) > radius + limit {
            return None;
        }
        let mut best: Option<f64> = None;
        if self.unknown == UnknownCells::Occupied {
            let (w, h) = (self.width as f64 * res, self.height as f64 * res);
            let inside = local
                .iter()
                .map(|p| p.x.min(p.y).min(w - p.x).min(h - p.y))
                .fold(f64::INFINITY, f64::min);
            let d = inside.max(0.0);
            if d <= limit {
                best = Some(d);
            }
        }
        let (mut lo, mut hi) = (local[0], local[0]);
        for p in &local {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let grow = limit + 1e-9;
        let clamp = |v: f64, n: usize| (v / res).floor().clamp(0.0, n as f64) as usize;
        let (i0, i1) = (
            clamp(lo.x - grow, self.width),
            clamp(hi.x + grow, self.width - 1),
        );
        let (j0, j1) = (
            clamp(lo.y - grow, self.height),
            clamp(hi.y + grow, self.height - 1),
        );
        // No point of a cell's square is nearer the polygon than its centre's distance from the
        // polygon's circle less half the cell's diagonal: cells that cannot beat the limit, or
        // the nearest found, are passed over without the exact test.
        let half_diagonal = std::f64::consts::FRAC_1_SQRT_2 * res;
        for j in j0..=j1.min(self.height - 1) {
            for i in i0..=i1.min(self.width - 1) {
                if !self.blocks(self.cells[j * self.width + i]) {
                    continue;
                }
                let (x0, y0) = (i as f64 * res, j as f64 * res);
                let mid = Vector2::new(x0 + 0.5 * res, y0 + 0.5 * res);
                let bound = (mid - centre).norm() - radius - half_diagonal;
                if bound > grow || best.is_some_and(|b| bound >= b) {
                    continue;
                }
                let d = convex_distance(&local, &cell_square(x0, y0, res));
                // Touching within the rounding of the map's frame counts as meeting.
                if d <= CONTACT_SLACK {
                    return Some(0.0);
                }
                if d <= limit && best.is_none_or(|b| d < b) {
                    best = Some(d);
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::file::{decode_pgm, decode_png};
    use super::*;

    fn info(mode: MapMode, negate: bool) -> MapInfo {
        MapInfo {
            image: "m.pgm".into(),
            resolution: 0.1,
            origin: [0.0, 0.0, 0.0],
            negate,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode,
        }
    }

    fn grey(values: &[u8]) -> Image {
        Image {
            width: values.len(),
            height: 1,
            channels: 1,
            data: values.to_vec(),
        }
    }

    #[test]
    fn pixels_become_cells_by_the_thresholds_negate_and_mode() {
        use Cell::{Free as F, Occupied as O, Unknown as U};
        // occ = 1 − v/255: 0 → 1.0, 89 → 0.651, 90 → 0.647, 205 → 0.196, 206 → 0.192, 255 → 0.
        let img = grey(&[0, 89, 90, 205, 206, 255]);
        let cells = |info: &MapInfo| (0..6).map(|i| classify(&img, i, info)).collect::<Vec<_>>();
        assert_eq!(cells(&info(MapMode::Trinary, false)), [O, O, U, U, F, F]);
        // Negated, occ = v/255.
        assert_eq!(cells(&info(MapMode::Trinary, true)), [F, U, U, O, O, O]);
        // Scale: the cells between the thresholds have a cost below 100.
        assert_eq!(cells(&info(MapMode::Scale, false)), [O, O, F, F, F, F]);
        // Raw: the values themselves.
        let raw = grey(&[0, 99, 100, 101, 255]);
        let r: Vec<_> = (0..5)
            .map(|i| classify(&raw, i, &info(MapMode::Raw, false)))
            .collect();
        assert_eq!(r, [F, F, O, U, U]);
        // Colours average; a transparent pixel is unknown in scale mode, and its opacity
        // averages in (here: black, transparent → shade 0 → occupied) in trinary mode.
        let rgba = Image {
            width: 2,
            height: 1,
            channels: 4,
            data: vec![255, 255, 255, 255, 0, 0, 0, 0],
        };
        assert_eq!(classify(&rgba, 0, &info(MapMode::Scale, false)), F);
        assert_eq!(classify(&rgba, 1, &info(MapMode::Scale, false)), U);
        assert_eq!(classify(&rgba, 1, &info(MapMode::Trinary, false)), O);
    }

    #[test]
    fn the_distance_field_is_the_brute_force_distance_to_the_nearest_blocked_centre() {
        let (w, h) = (37, 23);
        let mut seed = 11u64;
        let cells: Vec<Cell> = (0..w * h)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                match seed >> 60 {
                    0 => Cell::Occupied,
                    1 => Cell::Unknown,
                    _ => Cell::Free,
                }
            })
            .collect();
        for unknown in [UnknownCells::Occupied, UnknownCells::Free] {
            let map = OccupancyMap::from_cells(&cells, w, info(MapMode::Trinary, false), unknown)
                .unwrap();
            for j in 0..h {
                for i in 0..w {
                    let mut best = f64::INFINITY;
                    for (k, &c) in map.cells.iter().enumerate() {
                        if map.blocks(c) {
                            let (a, b) = ((k % w) as f64 - i as f64, (k / w) as f64 - j as f64);
                            best = best.min(a.hypot(b) * 0.1);
                        }
                    }
                    let got = f64::from(map.field[j * w + i]);
                    assert!((got - best).abs() < 1e-5, "({i}, {j}): {got} {best}");
                }
            }
        }
    }

    #[test]
    fn image_row_zero_is_the_top_and_the_origin_turns_the_map() {
        use Cell::{Free as F, Occupied as O};
        let mut i = info(MapMode::Trinary, false);
        i.origin = [1.0, 2.0, std::f64::consts::FRAC_PI_2];
        // 2 × 2 cells: the top-left one occupied. The map's x runs along the world's y.
        let map = OccupancyMap::from_cells(&[O, F, F, F], 2, i, UnknownCells::Occupied).unwrap();
        // Map point (0.05, 0.15) (top-left cell) is world (1 − 0.15, 2 + 0.05).
        assert_eq!(map.cell_at(0.85, 2.05), Some(O));
        assert_eq!(map.cell_at(0.95, 2.05), Some(F));
        assert_eq!(map.cell_at(0.85, 2.15), Some(F));
        assert_eq!(map.cell_at(1.05, 2.05), None);
    }

    #[test]
    fn pgm_and_png_decode_to_the_same_pixels() {
        let p5 = b"P5\n# a comment\n3 2\n255\n\x00\x80\xff\x10\x20\x30";
        let a = decode_pgm(p5).unwrap();
        assert_eq!(
            (a.width, a.height, a.data.clone()),
            (3, 2, vec![0, 128, 255, 16, 32, 48])
        );
        let p2 = b"P2 3 2 15\n0 8 15\n1 2 3\n";
        let b = decode_pgm(p2).unwrap();
        assert_eq!(b.data, [0, 136, 255, 17, 34, 51]);
        let mut png_bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut png_bytes, 3, 2);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&a.data).unwrap();
        }
        let c = decode_png(&png_bytes).unwrap();
        assert_eq!((c.width, c.height, c.channels, c.data), (3, 2, 1, a.data));
        assert!(
            decode_pgm(b"P5\n3 2\n255\n\x00\x01")
                .unwrap_err()
                .contains("truncated")
        );
    }

    #[test]
    fn a_footprint_meets_a_wall_cell_exactly() {
        use Cell::{Free as F, Occupied as O};
        // 10 × 10 cells of 0.1 m; column 6 (x from 0.6 to 0.7) is a wall.
        let cells: Vec<Cell> = (0..100).map(|k| if k % 10 == 6 { O } else { F }).collect();
        let map = OccupancyMap::from_cells(
            &cells,
            10,
            info(MapMode::Trinary, false),
            UnknownCells::Free,
        )
        .unwrap();
        let square = |x0: f64, x1: f64| {
            [
                Vector2::new(x0, 0.3),
                Vector2::new(x1, 0.3),
                Vector2::new(x1, 0.6),
                Vector2::new(x0, 0.6),
            ]
        };
        assert!(map.polygon_clear(&square(0.2, 0.59)));
        assert!(!map.polygon_clear(&square(0.2, 0.6)));
        let d = map.polygon_distance(&square(0.2, 0.5), 1.0).unwrap();
        assert!((d - 0.1).abs() < 1e-12, "{d}");
        assert_eq!(map.polygon_distance(&square(0.2, 0.5), 0.05), None);
    }
}
