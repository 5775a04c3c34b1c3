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
