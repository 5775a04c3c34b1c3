//! A generated building on an occupancy map, for the map tests and the map bench: `rooms` ×
//! `rooms` rooms of 5 m on a grid of 5 cm cells, walls 0.1 m thick, a 0.9 m door in the middle
//! of every inner wall (narrower than the 0.88 m disc of `robots/mobile-ur5`'s circumscribed
//! radius and margin plus a cell: only a base turned to face it passes), one table (0.8 m × 0.6 m, drawn on the map; the tests also give it as a
//! box) per room at a seeded place, and unknown patches in some rooms' far corners.

use std::sync::Arc;

use graspmap_query::Scene;
use graspmap_query::map::{Cell, MapInfo, MapMode, OccupancyMap, UnknownCells};

/// The map and the tables' centres (m, world x-y).
pub struct Building {
    pub map: Arc<OccupancyMap>,
    pub tables: Vec<[f64; 2]>,
    /// The cells in image order (row 0 at the top), as a PGM would hold them.
    pub cells: Vec<Cell>,
    pub width: usize,
}

/// A seeded linear congruential generator: uniform numbers in `[lo, hi)`.
pub struct Rng(pub u64);

impl Rng {
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

pub const RES: f64 = 0.05;

pub fn building(seed: u64, rooms: usize) -> Building {
    let mut rng = Rng(seed);
    let n = rooms * 100; // 5 m per room at 5 cm
    let side = n as f64 * RES;
    // Row j is the map's y = (j + 0.5)·RES (bottom up).
    let mut grid = vec![Cell::Free; n * n];
    let fill = |grid: &mut [Cell], x0: f64, y0: f64, x1: f64, y1: f64, cell: Cell| {
        let first = |v: f64| ((v / RES - 0.5).ceil().max(0.0) as usize).min(n);
        let (i0, i1) = (first(x0), first(x1));
        let (j0, j1) = (first(y0), first(y1));
        for j in j0..j1 {
            for i in i0..i1 {
                if cell == Cell::Occupied || grid[j * n + i] == Cell::Free {
                    grid[j * n + i] = cell;
                }
            }
        }
    };
    let wall = Cell::Occupied;
    fill(&mut grid, 0.0, 0.0, side, 0.1, wall);
    fill(&mut grid, 0.0, side - 0.1, side, side, wall);
    fill(&mut grid, 0.0, 0.0, 0.1, side, wall);
    fill(&mut grid, side - 0.1, 0.0, side, side, wall);
    for k in 1..rooms {
        let w = 5.0 * k as f64;
        for room in 0..rooms {
            let (a, b) = (5.0 * room as f64, 5.0 * room as f64 + 5.0);
            let (d0, d1) = (a + 2.05, a + 2.95); // the door
            fill(&mut grid, w - 0.05, a, w + 0.05, d0, wall);
            fill(&mut grid, w - 0.05, d1, w + 0.05, b, wall);
            fill(&mut grid, a, w - 0.05, d0, w + 0.05, wall);
            fill(&mut grid, d1, w - 0.05, b, w + 0.05, wall);
        }
    }
    let mut tables = Vec::new();
    for ry in 0..rooms {
        for rx in 0..rooms {
            let cx = 5.0 * rx as f64 + rng.range(1.2, 3.8);
            let cy = 5.0 * ry as f64 + rng.range(1.2, 3.8);
            fill(&mut grid, cx - 0.4, cy - 0.3, cx + 0.4, cy + 0.3, wall);
            tables.push([cx, cy]);
            if rng.range(0.0, 1.0) < 0.3 {
                let (x0, y0) = (5.0 * rx as f64 + 4.0, 5.0 * ry as f64 + 4.0);
                fill(&mut grid, x0, y0, x0 + 0.9, y0 + 0.9, Cell::Unknown);
            }
        }
    }
    let mut cells = Vec::with_capacity(n * n);
    for row in (0..n).rev() {
        cells.extend_from_slice(&grid[row * n..(row + 1) * n]);
    }
    let info = MapInfo {
        image: "building.pgm".into(),
        resolution: RES,
        origin: [0.0, 0.0, 0.0],
        negate: false,
        occupied_thresh: 0.65,
        free_thresh: 0.196,
        mode: MapMode::Trinary,
    };
    let map = OccupancyMap::from_cells(&cells, n, info, UnknownCells::Occupied).unwrap();
    Building {
        map: Arc::new(map),
        tables,
        cells,
        width: n,
    }
}

/// The building's map as map_server's files: `building.pgm` (P5, map_saver's shades: 0
/// occupied, 254 free, 205 unknown) and `building.yaml` in `dir`; the YAML file's path.
pub fn write_map(b: &Building, dir: &std::path::Path) -> std::path::PathBuf {
    let mut pgm = format!("P5\n{} {}\n255\n", b.width, b.cells.len() / b.width).into_bytes();
    pgm.extend(b.cells.iter().map(|c| match c {
        Cell::Occupied => 0u8,
        Cell::Free => 254,
        Cell::Unknown => 205,
    }));
    std::fs::write(dir.join("building.pgm"), pgm).unwrap();
    let yaml = dir.join("building.yaml");
    std::fs::write(
        &yaml,
        format!(
            "image: building.pgm\nresolution: {RES}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        ),
    )
    .unwrap();
    yaml
}

/// A task on the building: a block on table `a`'s near edge, to table `b` (kind 2), to a seeded
/// spot on table `a` itself (kind 3), or pick only (kind 0 from table `a`, kind 1 from table
/// `b`); the start in the middle of the room of table `a` or of table `b`.
pub fn task_scene(b: &Building, rng: &mut Rng, kind: usize) -> Scene {
    let n = b.tables.len();
    let k = (rng.range(0.0, n as f64) as usize).min(n - 1);
    let other = (rng.range(0.0, n as f64) as usize).min(n - 1);
    let (ta, tb) = (b.tables[k], b.tables[other]);
    let room_centre = |t: [f64; 2]| {
        [
            (t[0] / 5.0).floor() * 5.0 + 2.5,
            (t[1] / 5.0).floor() * 5.0 + 2.5,
        ]
    };
    // The start: the middle of a room, nudged off its table.
    let mut start = room_centre(if rng.range(0.0, 1.0) < 0.5 { ta } else { tb });
    let table_at_start = b
        .tables
        .iter()
        .any(|t| (t[0] - start[0]).abs() < 1.2 && (t[1] - start[1]).abs() < 1.1);
    if table_at_start {
        start[1] -= 1.6;
    }
    let side = if rng.range(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
    let pick = [ta[0] + 0.2 * side, ta[1], 0.78];
    let place = [tb[0], tb[1] + 0.15 * side, 0.78];
    let mut text = format!(
        "[start]\nx = {}\ny = {}\nyaw = {}\n",
        start[0],
        start[1],
        rng.range(-3.0, 3.0)
    );
    for (i, t) in b.tables.iter().enumerate() {
        text += &format!(
            "[[obstacles]]\nname = \"table{i}\"\ncenter = [{}, {}, 0.36]\nsize = [0.8, 0.6, 0.72]\n",
            t[0], t[1]
        );
    }
    let (pick, place) = match kind {
        0 => (pick, None),
        1 => ([place[0], place[1], 0.78], None),
        2 => (pick, Some(place)),
        _ => (
            pick,
            Some([
                ta[0] + rng.range(-0.3, 0.3),
                ta[1] + rng.range(-0.2, 0.2),
                0.78,
            ]),
        ),
    };
    text += &format!(
        "[object]\nname = \"block\"\nsize = [0.05, 0.05, 0.12]\npick = {{ xyz = [{}, {}, {}] }}\n",
        pick[0], pick[1], pick[2]
    );
    if let Some(p) = place {
        text += &format!("place = {{ xyz = [{}, {}, {}] }}\n", p[0], p[1], p[2]);
    }
    text +=
        "[[grasps]]\nrpy = [3.14159265, 0.0, 0.0]\nfree_axis = [0.0, 0.0, 1.0]\nstep_deg = 15.0\n";
    Scene::from_toml_str(&text)
        .unwrap()
        .with_map(b.map.clone())
        .unwrap()
}
