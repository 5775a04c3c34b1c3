//! Where the joints before a spherical wrist can put its centre: a map that proves a place out of
//! their reach, tested in a few dozen flops.
//!
//! The wrist centre `W` of a [`SphericalWrist`] is carried by the joints before the wrist. The
//! first of them, when revolute, turns `W` about its own axis, so in cylindrical coordinates
//! about that axis (radius `ρ`, height `h`, angle `φ`) it leaves `ρ` and `h` alone and adds its
//! value to `φ`. The map is a grid over `(ρ, h)` whose cells hold the angles, in 512 bins a turn
//! (128 at [`MapResolution::Coarse`]), that the other joints give `W` with the first at zero. A
//! place is admitted when its cell holds an angle that the first joint's limits can turn into
//! the place's own.
//!
//! The map is built from a regular grid over the other joints' ranges (about a million
//! configurations). Every configuration within the limits lies within half a grid spacing of a
//! grid point in each joint, and turning joint `k` by `Δ` moves `W` by at most `Δ` times its
//! distance to the joint's axis, which is at most the length of the chain from that joint to
//! `W` (a prismatic joint moves it by `Δ` itself). So every place the joints reach lies within
//! `δ = Σ_k L_k Δ_k / 2` of where some grid point puts `W`; the map marks every cell and angle
//! bin within `δ` (and the caller's tolerance) of each, so a place it does not admit lies farther
//! than that from every place the joints reach. The cells (a quarter of that reach a side, a half
//! at [`MapResolution::Coarse`]) and bins add their own width to what it admits beyond it. Unlike the search of
//! [`SphericalWrist::reach`], a rejection is a proof, and a place near the edge of reach (closer
//! than about `δ`, a couple of centimetres on the PR2 and TIAGo) is admitted and left to a solver.

use nalgebra::{Matrix3, Vector3};

use crate::model::{Joint, Model};
use crate::spatial::Pose;
use crate::wrist::SphericalWrist;

/// Words of a cell's angle bins, enough for [`MapResolution::Fine`]'s.
const WORDS: usize = 8;

/// The angle bins of a cell: bit `b % 64` of word `b / 64` for bin `b` (the words past the
/// resolution's bins stay empty).
type Bins = [u64; WORDS];

/// How finely a [`WristMap`] resolves where the centre can be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapResolution {
    /// 128 angle bins a turn, `(ρ, h)` cells of half the map's reach, every cell within the
    /// reach along `ρ` and along `h` marked (a square): the map of tables before the solver
    /// setting `wrist_map_fine`.
    Coarse,
    /// 512 angle bins a turn, cells of a quarter of the reach, the cells within the reach as a
    /// disc: it admits less beyond the reach (on the coarse presets, 324 PR2 and 2,913 TIAGo
    /// targets that the coarse map admits and no configuration reaches), for 1.1–1.3× the coarse
    /// map's build time (`docs/benchmarks.md`).
    Fine,
}

impl MapResolution {
    /// Angle bins a turn (a multiple of 64, at most `64 · WORDS`).
    fn bins(self) -> usize {
        match self {
            MapResolution::Coarse => 128,
            MapResolution::Fine => 512,
        }
    }

    /// Cells along the map's reach.
    fn cells_per_reach(self) -> f64 {
        match self {
            MapResolution::Coarse => 2.0,
            MapResolution::Fine => 4.0,
        }
    }
}

/// Grid points over the joints after the first, before the wrist (their product, about).
const SAMPLES: f64 = 1_048_576.0;

/// The map of where the joints before a spherical wrist can put its centre (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WristMap {
    /// The first joint's frame at zero, in the base frame.
    frame: Pose,
    /// The first joint's axis and two unit vectors completing a right-handed frame, in `frame`.
    axis: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    /// Side of a square `(ρ, h)` cell (m).
    cell: f64,
    /// Cells along `ρ` (from 0) and along `h` (from `h0`).
    rho_cells: usize,
    h_cells: usize,
    h0: f64,
    /// Per cell (`ρ` index times `h_cells` plus `h` index), the angle bins it holds.
    masks: Vec<Bins>,
    /// Angle bins a turn, and whether the cells within reach are a disc (else a square).
    bins: usize,
    disc: bool,
    /// The first joint's limits (rad), `None` when it turns a whole revolution or more.
    first: Option<(f64, f64)>,
    /// How far beyond a grid point's `W` the cells are marked (m): `δ` and the tolerance.
    reach: f64,
    /// Grid points the map was built from.
    samples: usize,
}

impl WristMap {
    /// The map of `model`'s wrist centre, marked `tol` (m) beyond where the joints can put it
    /// (the distance from its place at which `W` counts as there). `None` when the first joint is
    /// prismatic, when more than three joints lie between it and the wrist (a grid over four or
    /// more would need too many points for a useful `δ`), or when one of them is a prismatic
    /// joint of unbounded travel.
    ///
    /// Deterministic; costs about a million products of a 3×3 matrix and a vector (tens of
    /// milliseconds).
    pub fn new(model: &Model, wrist: &SphericalWrist, tol: f64) -> Option<WristMap> {
        Self::with_resolution(model, wrist, tol, MapResolution::Fine)
    }

    /// [`WristMap::new`] at `resolution`.
    pub fn with_resolution(
        model: &Model,
        wrist: &SphericalWrist,
        tol: f64,
        resolution: MapResolution,
    ) -> Option<WristMap> {
        let m = wrist.joints();
        let joints = &model.joints()[..m];
        let first = joints.first()?;
        if !first.kind.is_rotational() || m > 4 {
            return None;
        }
        let in_body = wrist.in_body();
        // Per joint after the first: its grid, and the bound on how far it moves `W` per radian
        // (or per metre).
        let span = |j: &Joint| {
            if j.kind.is_rotational() && j.upper - j.lower >= std::f64::consts::TAU {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (j.lower, j.upper)
            }
        };
        let lever = |k: usize| {
            if !joints[k].kind.is_rotational() {
                return 1.0;
            }
            let mut l = in_body.norm();
            for j in &joints[k + 1..] {
                l += j.origin.pos.norm();
                if !j.kind.is_rotational() {
                    l += j.lower.abs().max(j.upper.abs());
                }
            }
            l
        };
        // A prismatic joint of unbounded travel cannot be gridded.
        if (1..m).any(|k| {
            let (lo, hi) = span(&joints[k]);
            !(hi - lo).is_finite()
        }) {
            return None;
        }
        let weights: Vec<f64> = (1..m)
            .map(|k| {
                let (lo, hi) = span(&joints[k]);
                lever(k) * (hi - lo)
            })
            .collect();
        let moving: Vec<f64> = weights.iter().copied().filter(|&w| w > 0.0).collect();
        let scale = if moving.is_empty() {
            0.0
        } else {
            (SAMPLES / moving.iter().product::<f64>()).powf(1.0 / moving.len() as f64)
        };
        let counts: Vec<usize> = weights
            .iter()
            .map(|&w| {
                if w > 0.0 {
                    ((w * scale).round() as usize).max(2)
                } else {
                    1
                }
            })
            .collect();
        let mut delta = 0.0;
        let grids: Vec<Vec<f64>> = (1..m)
            .map(|k| {
                let (lo, hi) = span(&joints[k]);
                let n = counts[k - 1];
                if n == 1 {
                    return vec![lo];
                }
                let step = (hi - lo) / (n - 1) as f64;
                delta += lever(k) * step / 2.0;
                (0..n).map(|i| lo + step * i as f64).collect()
            })
            .collect();
        let reach = delta + tol + 1e-9;

        // The first joint's frame at zero (the joint frame, its rotation the identity).
        let mut data = model.new_data();
        let q = crate::data::JointVec::zeros(model.dof());
        crate::algorithm::forward_kinematics_prefix(model, &mut data, &q, 1);
        let frame = data.bodies[1];
        let axis = first.axis.normalize();
        let e1 = if axis.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = (e1 - axis * axis.dot(&e1)).normalize();
        let e2 = axis.cross(&e1);

        // `W` lies within `radius` of the first joint's origin.
        let radius = lever(0) + reach;
        let cell = (reach / resolution.cells_per_reach()).max(1e-3);
        let rho_cells = (radius / cell).ceil() as usize + 2;
        let h_cells = 2 * rho_cells;
        let h0 = -(rho_cells as f64) * cell;
        let mut map = WristMap {
            frame,
            axis,
            e1,
            e2,
            cell,
            rho_cells,
            h_cells,
            h0,
            masks: vec![[0; WORDS]; rho_cells * h_cells],
            bins: resolution.bins(),
            disc: resolution == MapResolution::Fine,
            first: (first.upper - first.lower < std::f64::consts::TAU)
                .then_some((first.lower, first.upper)),
            reach,
            samples: 0,
        };

        // Every grid point, the joints' transforms composed outside in; the last joint's images
        // of `W` computed once.
        let locals: Vec<Vec<Pose>> = (1..m)
            .map(|k| grids[k - 1].iter().map(|&v| local(&joints[k], v)).collect())
            .collect();
        let mut raw = vec![[0u64; WORDS]; map.masks.len()];
        let mut stamp = |p: Vector3<f64>, samples: &mut usize| {
            *samples += 1;
            let (rho, h, phi) = map.cylindrical(&p);
            if let Some(c) = map.cell_of(rho, h) {
                let b = bin(phi, map.bins);
                raw[c][b / 64] |= 1 << (b % 64);
            }
        };
        let mut samples = 0;
        match locals.split_last() {
            None => stamp(in_body, &mut samples),
            Some((last, outer)) => {
                let tips: Vec<Vector3<f64>> =
                    last.iter().map(|l| l.transform_point(&in_body)).collect();
                let mut index = vec![0usize; outer.len()];
                'grid: loop {
                    let mut pose = Pose::IDENTITY;
                    for (level, &i) in index.iter().enumerate() {
                        pose = pose.mul(&outer[level][i]);
                    }
                    for t in &tips {
                        stamp(pose.rot * t + pose.pos, &mut samples);
                    }
                    // The next grid point of the outer joints, the last of them fastest.
                    for level in (0..outer.len()).rev() {
                        index[level] += 1;
                        if index[level] < outer[level].len() {
                            continue 'grid;
                        }
                        index[level] = 0;
                    }
                    break;
                }
            }
        }
        map.samples = samples;
        map.dilate(raw);
        Some(map)
    }

    /// Whether the joints before the wrist may put the centre at `place` (base frame, m), within
    /// the tolerance the map was built with: `false` is a proof that no configuration within the
    /// limits does.
    pub fn admits(&self, place: &Vector3<f64>) -> bool {
        let p = self.frame.rot.transpose() * (place - self.frame.pos);
        let (rho, h, phi) = self.cylindrical(&p);
        let Some(c) = self.cell_of(rho, h) else {
            return false;
        };
        let mask = &self.masks[c];
        match self.first {
            _ if is_empty(mask) => false,
            None => true,
            // The first joint turns an angle `a` of the map into `a + q` for `q` in its limits.
            Some((lo, hi)) => {
                let w = window(phi - hi, hi - lo, self.bins);
                mask.iter().zip(&w).any(|(m, w)| m & w != 0)
            }
        }
    }

    /// How far beyond the places the joints reach the map admits (m): the grid's `δ` and the
    /// tolerance; beyond them, up to the diagonal of two `(ρ, h)` cells (each a quarter of this
    /// a side, a half at [`MapResolution::Coarse`]) and a few angle bins more.
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Grid points the map was built from.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// `(ρ, h, φ)` of a point in the first joint's frame.
    fn cylindrical(&self, p: &Vector3<f64>) -> (f64, f64, f64) {
        let (x, y) = (p.dot(&self.e1), p.dot(&self.e2));
        ((x * x + y * y).sqrt(), p.dot(&self.axis), y.atan2(x))
    }

    /// The cell of `(ρ, h)`, `None` off the grid.
    fn cell_of(&self, rho: f64, h: f64) -> Option<usize> {
        let i = (rho / self.cell).floor();
        let k = ((h - self.h0) / self.cell).floor();
        (i >= 0.0 && k >= 0.0 && (i as usize) < self.rho_cells && (k as usize) < self.h_cells)
            .then(|| i as usize * self.h_cells + k as usize)
    }

    /// Marks, from the cells and bins the grid points fell in (`raw`), every cell and bin within
    /// `reach` of one: the angle first (a point within `reach` of one at radius `ρ` is within
    /// `asin(reach/ρ)` of its angle, any angle when `ρ ≤ reach`), then `(ρ, h)`: a cell whose
    /// nearest point to a marked cell is within `reach` of it (`(ρ, h)` are 1-Lipschitz in the
    /// place, so two places whose cells are farther apart are farther apart too).
    fn dilate(&mut self, mut raw: Vec<Bins>) {
        let width = std::f64::consts::TAU / self.bins as f64;
        for i in 0..self.rho_cells {
            let rho = i as f64 * self.cell;
            let turn = if rho <= self.reach {
                self.bins
            } else {
                ((self.reach / rho).asin() / width).floor() as usize + 1
            };
            for k in 0..self.h_cells {
                let m = &mut raw[i * self.h_cells + k];
                *m = spread(m, turn, self.bins);
            }
        }
        // The cell offsets within reach: `(|di| − 1)` and `(|dk| − 1)` whole cells lie between
        // two cells that far apart.
        let r = (self.reach / self.cell).floor() as usize + 1;
        let reach2 = (self.reach / self.cell).powi(2);
        let gap = |d: usize| d.saturating_sub(1) as f64;
        let spans: Vec<usize> = (0..=r)
            .map(|di| {
                if !self.disc {
                    return r;
                }
                (0..=r)
                    .take_while(|&dk| gap(di).powi(2) + gap(dk).powi(2) <= reach2)
                    .last()
                    .unwrap_or(0)
            })
            .collect();
        let (nr, nh) = (self.rho_cells, self.h_cells);
        for m in self.masks.iter_mut() {
            *m = [0; WORDS];
        }
        // For each `ρ` offset, the cells along `h` within its span, then moved by the offset.
        let mut along = vec![[0u64; WORDS]; raw.len()];
        for (di, &span) in spans.iter().enumerate() {
            for i in 0..nr {
                for k in 0..nh {
                    let mut m = [0u64; WORDS];
                    for kk in k.saturating_sub(span)..(k + span + 1).min(nh) {
                        or_into(&mut m, &raw[i * nh + kk]);
                    }
                    along[i * nh + k] = m;
                }
            }
            for i in 0..nr {
                for ii in [
                    i.checked_sub(di),
                    Some(i + di).filter(|&ii| di > 0 && ii < nr),
                ]
                .into_iter()
                .flatten()
                {
                    for k in 0..nh {
                        let src = along[ii * nh + k];
                        or_into(&mut self.masks[i * nh + k], &src);
                    }
                }
            }
        }
    }
}

/// Joint `j`'s transform at `v`: its child body in its parent's frame.
fn local(j: &Joint, v: f64) -> Pose {
    if j.kind.is_rotational() {
        let (s, c) = v.sin_cos();
        let rot: Matrix3<f64> = j.r_a + j.r_b * s + j.r_c * (1.0 - c);
        Pose {
            rot,
            pos: j.origin.pos,
        }
    } else {
        Pose {
            rot: j.r_a,
            pos: j.origin.pos + j.origin_axis * v,
        }
    }
}

/// The angle bin of `phi` (rad, any turn) of `bins` a turn.
fn bin(phi: f64, bins: usize) -> usize {
    let width = std::f64::consts::TAU / bins as f64;
    (phi.rem_euclid(std::f64::consts::TAU) / width) as usize % bins
}

/// Whether no bin is set.
fn is_empty(m: &Bins) -> bool {
    m.iter().all(|&w| w == 0)
}

/// `a |= b`, bin by bin.
fn or_into(a: &mut Bins, b: &Bins) {
    for (x, y) in a.iter_mut().zip(b) {
        *x |= y;
    }
}

/// Every one of `bins` bins.
fn all(bins: usize) -> Bins {
    let mut m = [0; WORDS];
    m[..bins / 64].fill(u64::MAX);
    m
}

/// The bins of `m` turned by `t` bins towards higher angles, cyclic over `bins`.
fn turned(m: &Bins, t: usize, bins: usize) -> Bins {
    let words = bins / 64;
    let t = t % bins;
    let (whole, bits) = (t / 64, t % 64);
    let mut out = [0u64; WORDS];
    for (j, &w) in m[..words].iter().enumerate() {
        let d = (j + whole) % words;
        out[d] |= w << bits;
        if bits > 0 {
            out[(d + 1) % words] |= w >> (64 - bits);
        }
    }
    out
}

/// The bins within `turn` of a bin of `m` (all of them at `turn ≥ bins / 2`).
fn spread(m: &Bins, turn: usize, bins: usize) -> Bins {
    if is_empty(m) {
        return [0; WORDS];
    }
    if 2 * turn >= bins {
        return all(bins);
    }
    // `out` holds the bins within `covered` of `m`; each round widens it by up to `covered + 1`.
    let (mut out, mut covered) = (*m, 0);
    while covered < turn {
        let step = (covered + 1).min(turn - covered);
        let (up, down) = (turned(&out, step, bins), turned(&out, bins - step, bins));
        or_into(&mut out, &up);
        or_into(&mut out, &down);
        covered += step;
    }
    out
}

/// The bins (of `bins` a turn) an angle interval from `start` (rad, any turn) of length
/// `length` (rad) meets.
fn window(start: f64, length: f64, bins: usize) -> Bins {
    let width = std::f64::consts::TAU / bins as f64;
    let count = (length / width).floor() as usize + 2;
    if count >= bins {
        return all(bins);
    }
    let mut run = [0u64; WORDS];
    for (j, w) in run.iter_mut().enumerate() {
        let lo = j * 64;
        if count >= lo + 64 {
            *w = u64::MAX;
        } else if count > lo {
            *w = (1u64 << (count - lo)) - 1;
        }
    }
    turned(&run, bin(start, bins), bins)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BINS: usize = 512;

    /// The bins of `m` as a list.
    fn set(m: &Bins) -> Vec<usize> {
        (0..64 * WORDS)
            .filter(|&b| m[b / 64] >> (b % 64) & 1 == 1)
            .collect()
    }

    fn one(b: usize) -> Bins {
        let mut m = [0; WORDS];
        m[b / 64] |= 1 << (b % 64);
        m
    }

    #[test]
    fn turning_spreading_and_windows_wrap_around_the_turn() {
        assert_eq!(set(&turned(&one(510), 5, BINS)), vec![3]);
        assert_eq!(set(&turned(&one(63), 1, BINS)), vec![64]);
        assert_eq!(set(&turned(&one(3), BINS - 5, BINS)), vec![510]);
        assert_eq!(set(&turned(&one(126), 5, 128)), vec![3]);
        assert_eq!(
            set(&spread(&one(1), 3, BINS)),
            vec![0, 1, 2, 3, 4, 510, 511]
        );
        assert_eq!(set(&spread(&one(1), 3, 128)), vec![0, 1, 2, 3, 4, 126, 127]);
        for turn in [1, 2, 5, 63, 64, 65, 200] {
            let got = set(&spread(&one(100), turn, BINS));
            let want: Vec<usize> = (100 - turn.min(100)..=100 + turn)
                .chain((BINS + 100 - turn..BINS).filter(|_| turn > 100))
                .map(|b| b % BINS)
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect();
            assert_eq!(got, want, "turn {turn}");
        }
        assert_eq!(set(&spread(&one(0), 64, 128)).len(), 128);
        let width = std::f64::consts::TAU / BINS as f64;
        // From the middle of bin 510, 3.5 bins long: bins 510, 511, 0, 1 and the one after.
        let w = window(510.5 * width, 3.5 * width, BINS);
        assert_eq!(set(&w), vec![0, 1, 2, 510, 511]);
        assert_eq!(set(&window(0.0, 7.0, BINS)).len(), BINS);
        assert_eq!(set(&window(0.0, 7.0, 128)).len(), 128);
    }
}
