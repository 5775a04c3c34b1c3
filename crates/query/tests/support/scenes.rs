//! Seeded random scenes of two tables, shared by the tests and the benchmark.

/// A small deterministic generator (64-bit LCG, Knuth's constants).
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[0, 1)`.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// A table standing on the floor: centre in the floor plane, footprint, height, yaw (m, rad).
pub struct Table {
    pub xy: [f64; 2],
    pub size: [f64; 2],
    pub height: f64,
    pub yaw: f64,
}

/// A block picked from one table and placed on another, grasped from above with a free
/// vertical axis.
pub struct TwoTables {
    pub start_yaw: f64,
    pub pick_table: Table,
    pub place_table: Table,
    /// Block positions in the floor plane; the block stands on its table.
    pub pick: [f64; 2],
    pub place: [f64; 2],
    pub place_yaw: f64,
    pub step_deg: f64,
}

fn table(name: &str, t: &Table) -> String {
    format!(
        "[[obstacles]]\nname = \"{name}\"\ncenter = [{}, {}, {}]\nsize = [{}, {}, {}]\nyaw = {}\n",
        t.xy[0],
        t.xy[1],
        t.height / 2.0,
        t.size[0],
        t.size[1],
        t.height,
        t.yaw
    )
}

/// The scene as TOML (docs/scene-format.md).
pub fn two_tables(s: &TwoTables) -> String {
    format!(
        r#"[start]
x = 0.0
y = 0.0
yaw = {yaw}
{pick_table}{place_table}[object]
name = "block"
size = [0.05, 0.05, 0.12]
pick = {{ xyz = [{ox}, {oy}, {oz}] }}
place = {{ xyz = [{qx}, {qy}, {qz}], rpy = [0.0, 0.0, {qyaw}] }}
[[grasps]]
rpy = [3.14159265, 0.0, 0.0]
free_axis = [0.0, 0.0, 1.0]
step_deg = {step}
"#,
        yaw = s.start_yaw,
        pick_table = table("pick_table", &s.pick_table),
        place_table = table("place_table", &s.place_table),
        ox = s.pick[0],
        oy = s.pick[1],
        oz = s.pick_table.height + 0.06,
        qx = s.place[0],
        qy = s.place[1],
        qz = s.place_table.height + 0.06,
        qyaw = s.place_yaw,
        step = s.step_deg,
    )
}

/// The query bench's scene sets as TOML: 60 "single" scenes (seed 5: the tables side by side,
/// the paper's first simulation) or 60 "two" scenes (seed 11: the tables 2.5–3.5 m apart, the
/// second). Written to `crates/query/benches/scenes/` by the `bench_scenes` example, so that
/// the Rust and the Python benches plan the same scenes.
pub fn bench_set(far: bool) -> Vec<String> {
    let mut rng = Lcg(if far { 11 } else { 5 });
    (0..60)
        .map(|_| {
            let (tx, ty) = (rng.range(1.2, 2.0), rng.range(-1.0, 1.0));
            let th = rng.range(0.5, 0.85);
            let (dist, ang) = if far {
                (rng.range(2.5, 3.5), rng.range(0.0, std::f64::consts::TAU))
            } else {
                (0.7, std::f64::consts::FRAC_PI_2)
            };
            let (px, py) = (tx + dist * ang.cos(), ty + dist * ang.sin());
            let ph = if far { rng.range(0.5, 0.85) } else { th };
            let start_yaw = rng.range(-3.0, 3.0);
            let pick_table = Table {
                xy: [tx, ty],
                size: [0.8, 0.6],
                height: th,
                yaw: if far { rng.range(-0.5, 0.5) } else { 0.0 },
            };
            let pick = [
                tx - 0.25 + rng.range(-0.05, 0.05),
                ty + 0.15 + rng.range(-0.05, 0.05),
            ];
            let place = [
                px - 0.25 + rng.range(-0.05, 0.05),
                py - 0.15 + rng.range(-0.05, 0.05),
            ];
            two_tables(&TwoTables {
                start_yaw,
                pick_table,
                place_table: Table {
                    xy: [px, py],
                    size: [0.8, 0.6],
                    height: ph,
                    yaw: 0.0,
                },
                pick,
                place,
                place_yaw: rng.range(-3.0, 3.0),
                step_deg: 10.0,
            })
        })
        .collect()
}

/// The file name of scene `i` of a bench set: `single-07.toml`, `two-59.toml`.
pub fn bench_file_name(far: bool, i: usize) -> String {
    format!("{}-{i:02}.toml", if far { "two" } else { "single" })
}
