//! Necessary conditions for a TCP pose to be reachable, cheap enough to
//! reject targets before any solver runs.
//!
//! Take a point `A` on the first joint's axis (fixed in the base frame) and
//! a point `W` on the last joint's axis, carried by the last body (so fixed
//! in the TCP frame: a target TCP pose places it). Three measures of `W`
//! depend on neither the first joint (for a revolute one, a rotation about
//! an axis through `A`) nor the last (a rotation about an axis through
//! `W`): its distance to `A`, its distance to the first axis and its height
//! along that axis. Each is a function of the joints in between, with a
//! minimum and a maximum over all configurations within the limits. A
//! target whose `W` lies outside any of those ranges cannot be reached by
//! any configuration, whatever the solver. For a UR5 with `A` at the
//! shoulder and `W` at the wrist centre: `0.109 m ≤ |W − A| ≤ 0.918 m`
//! (`d4` and `√((|a2| + |a3| + d5)² + d4²)`), and `W` never comes nearer
//! than `d4` to the base axis. Together they reject targets near the edge
//! of reach with the hand turned away from the base and targets whose wrist
//! would sit in the column above the base, the costliest rows of a table to
//! prove unreachable by solving.
//!
//! One step further in: a point `P` of the second-to-last axis is carried
//! by the body before the last joint, so in the TCP frame it lies on a
//! circle about the last axis (radius `d5` on the UR5, where `P` is the
//! wrist 1–wrist 2 intersection). Its distance to `A` depends on neither the
//! first joint nor the second-to-last, and has its own range over all
//! configurations (`√((|a2| − |a3|)² + d4²)` to `√((|a2| + |a3|)² + d4²)` on
//! the UR5); a target whose whole circle lies outside that range is
//! unreachable too. The distances from `A` to a circle have a closed form, so
//! the test costs a few dozen flops.
//!
//! `A` is the point of the first axis closest to the second, `W` the point of
//! the last axis closest to the one before (each axis's origin where the two
//! are parallel). The extrema come from a multi-start projected gradient
//! search (4,096 seeded configurations, the 12 best of each kind refined),
//! not from a closed form, so [`ReachBounds::admits`] adds
//! [`ReachBounds::SLACK`] on both sides, besides the solver tolerances.

use nalgebra::Vector3;

use crate::algorithm::forward_kinematics;
use crate::data::{Data, JointVec};
use crate::model::{MAX_DOF, Model};
use crate::rmrc::clamp_into_limits;
use crate::sample::SplitMix64;
use crate::spatial::Pose;

/// Bounds on the distance between a point of the first joint's axis and a
/// point of the last joint's axis over every configuration (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ReachBounds {
    anchor: Vector3<f64>,
    axis: Vector3<f64>,
    wrist: Vector3<f64>,
    min: f64,
    max: f64,
    radial: (f64, f64),
    height: (f64, f64),
    second: Option<WristCircle>,
}

/// The circle, in the TCP frame, on which the last joint carries a point of
/// the joint axis before it; with the bounds of that point's distance to
/// the anchor over all configurations.
#[derive(Clone, Debug, PartialEq)]
pub struct WristCircle {
    /// Centre, on the last joint's axis (m, TCP frame).
    pub center: Vector3<f64>,
    /// Unit normal: the last joint's axis (TCP frame).
    pub normal: Vector3<f64>,
    /// Radius (m).
    pub radius: f64,
    /// Smallest distance of the point to the anchor, as found by the search (m).
    pub min: f64,
    /// Largest distance of the point to the anchor, as found by the search (m).
    pub max: f64,
}

/// A point fixed in one body of the chain (`bodies[body]`).
#[derive(Clone, Copy)]
struct Carried {
    body: usize,
    local: Vector3<f64>,
}

impl Carried {
    fn at(&self, data: &Data) -> Vector3<f64> {
        data.bodies[self.body].transform_point(&self.local)
    }
}

/// What the search bounds: the distance to the anchor, the distance to the
/// first axis, the signed height along it.
#[derive(Clone, Copy)]
enum Measure {
    Anchor,
    Radial,
    Height,
}

impl ReachBounds {
    /// Added to both sides of the shell by [`ReachBounds::admits`] (m): a
    /// margin for the numerical search of the extrema.
    pub const SLACK: f64 = 1e-3;

    /// Computes the bounds of `model`; `None` for a chain of fewer than two
    /// joints or with a prismatic joint of unbounded travel.
    ///
    /// Costs a few milliseconds (about 4,000 forward kinematics and a few
    /// hundred gradient steps); deterministic.
    pub fn new(model: &Model) -> Option<ReachBounds> {
        let n = model.dof();
        if n < 2
            || model
                .joints()
                .iter()
                .any(|j| !j.kind.is_rotational() && !(j.upper - j.lower).is_finite())
        {
            return None;
        }
        let mut data = model.new_data();
        let mut q0 = JointVec::zeros(n);
        clamp_into_limits(model, &mut q0);
        forward_kinematics(model, &mut data, &q0);
        let (p0, a0) = (data.bodies[1].pos, data.axes[0]);
        let (p1, a1) = (data.bodies[2].pos, data.axes[1]);
        let (pl, al) = (data.bodies[n].pos, data.axes[n - 1]);
        let (pm, am) = (data.bodies[n - 1].pos, data.axes[n - 2]);
        let anchor = closest_on_first(&p0, &a0, &p1, &a1);
        let wrist_base = closest_on_first(&pl, &al, &pm, &am);
        let tcp_inv = data.tcp.inverse();
        let wrist = tcp_inv.transform_point(&wrist_base);
        let mut b = ReachBounds {
            anchor,
            axis: a0,
            wrist,
            min: 0.0,
            max: 0.0,
            radial: (0.0, 0.0),
            height: (0.0, 0.0),
            second: None,
        };
        let w = Carried {
            body: n,
            local: data.bodies[n].inverse().transform_point(&wrist_base),
        };
        (b.min, b.max) = b.search(model, &mut data, w, Measure::Anchor);
        b.radial = b.search(model, &mut data, w, Measure::Radial);
        b.height = b.search(model, &mut data, w, Measure::Height);
        if n >= 3 && model.joints()[n - 1].kind.is_rotational() {
            // The point of the second-to-last axis closest to the axis before
            // it, carried by body n - 1: the last joint turns it on a circle
            // about the last axis. (The searches moved `data`: back to q0.)
            forward_kinematics(model, &mut data, &q0);
            let (pk, ak) = (data.bodies[n - 2].pos, data.axes[n - 3]);
            let second_base = closest_on_first(&pm, &am, &pk, &ak);
            let p2 = Carried {
                body: n - 1,
                local: data.bodies[n - 1].inverse().transform_point(&second_base),
            };
            let p_tcp = tcp_inv.transform_point(&second_base);
            let normal = tcp_inv.rot * al;
            let center = wrist + normal * (p_tcp - wrist).dot(&normal);
            let (min, max) = b.search(model, &mut data, p2, Measure::Anchor);
            b.second = Some(WristCircle {
                center,
                normal,
                radius: (p_tcp - center).norm(),
                min,
                max,
            });
        }
        Some(b)
    }

    /// The point on the first joint's axis, in the base frame (m).
    pub fn anchor(&self) -> Vector3<f64> {
        self.anchor
    }

    /// The point on the last joint's axis, in the TCP frame (m).
    pub fn wrist_in_tcp(&self) -> Vector3<f64> {
        self.wrist
    }

    /// The smallest distance between the two points over all
    /// configurations (m), as found by the search.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// The largest distance between the two points over all configurations
    /// (m), as found by the search.
    pub fn max(&self) -> f64 {
        self.max
    }

    /// The first joint's axis (unit, base frame).
    pub fn axis(&self) -> Vector3<f64> {
        self.axis
    }

    /// The smallest and largest distance between the wrist point and the
    /// first joint's axis over all configurations (m), as found by the search.
    pub fn radial(&self) -> (f64, f64) {
        self.radial
    }

    /// The lowest and highest signed height of the wrist point above the
    /// anchor along the first joint's axis over all configurations (m), as
    /// found by the search.
    pub fn height(&self) -> (f64, f64) {
        self.height
    }

    /// The circle of the second point and its distance bounds; `None` for
    /// chains of fewer than three joints or ending in a prismatic one.
    pub fn second_point(&self) -> Option<&WristCircle> {
        self.second.as_ref()
    }

    /// The distance between the anchor and the wrist point placed by the TCP
    /// pose `tcp` (base frame).
    pub fn distance(&self, tcp: &Pose) -> f64 {
        (tcp.transform_point(&self.wrist) - self.anchor).norm()
    }

    /// The wrist point placed by `tcp`: its distance to the anchor, to the
    /// first axis, and its height along that axis (m).
    pub fn measures(&self, tcp: &Pose) -> (f64, f64, f64) {
        let u = tcp.transform_point(&self.wrist) - self.anchor;
        let h = u.dot(&self.axis);
        (u.norm(), (u - self.axis * h).norm(), h)
    }

    /// `false` when no configuration puts the TCP within `tol_pos` (m) and
    /// `tol_rot` (rad) of `tcp`: the wrist point lies outside the shell by
    /// more than those tolerances allow (`tol_pos + tol_rot · |W|` in the TCP
    /// frame) plus [`ReachBounds::SLACK`].
    pub fn admits(&self, tcp: &Pose, tol_pos: f64, tol_rot: f64) -> bool {
        let slack = tol_pos + tol_rot * self.wrist.norm() + Self::SLACK;
        let (d, r, h) = self.measures(tcp);
        let inside = |v: f64, (lo, hi): (f64, f64)| v >= lo - slack && v <= hi + slack;
        if !(inside(d, (self.min, self.max)) && inside(r, self.radial) && inside(h, self.height)) {
            return false;
        }
        let Some(c) = &self.second else {
            return true;
        };
        // The distances from the anchor to the points of the circle span
        // [√(v_n² + (v_p − ρ)²), √(v_n² + (v_p + ρ)²)].
        let center = tcp.transform_point(&c.center);
        let normal = tcp.rot * c.normal;
        let v = self.anchor - center;
        let vn = v.dot(&normal);
        let vp = (v - normal * vn).norm();
        let near = (vn * vn + (vp - c.radius) * (vp - c.radius)).sqrt();
        let far = (vn * vn + (vp + c.radius) * (vp + c.radius)).sqrt();
        let slack = tol_pos + tol_rot * (c.center.norm() + c.radius) + Self::SLACK;
        far >= c.min - slack && near <= c.max + slack
    }

    /// The measure at the wrist point `w`, and the vector `c` whose dot
    /// product with a motion of `w` is the measure's derivative (for the
    /// distances, of half their square).
    fn measure(&self, w: &Vector3<f64>, m: Measure) -> (f64, Vector3<f64>) {
        let u = w - self.anchor;
        match m {
            Measure::Anchor => (0.5 * u.norm_squared(), u),
            Measure::Radial => {
                let perp = u - self.axis * u.dot(&self.axis);
                (0.5 * perp.norm_squared(), perp)
            }
            Measure::Height => (u.dot(&self.axis), self.axis),
        }
    }

    /// The measure's value in metres from [`ReachBounds::measure`]'s.
    fn metres(v: f64, m: Measure) -> f64 {
        match m {
            Measure::Height => v,
            _ => (2.0 * v).max(0.0).sqrt(),
        }
    }

    /// Multi-start projected gradient search for the extrema of a measure.
    fn search(&self, model: &Model, data: &mut Data, point: Carried, m: Measure) -> (f64, f64) {
        const SAMPLES: usize = 4096;
        const REFINED: usize = 12;
        let n = model.dof();
        let mut rng = SplitMix64::new(0x7265_6163_6862_6e64); // "reachbnd"
        let mut seeds: Vec<(f64, JointVec)> = Vec::with_capacity(SAMPLES);
        for _ in 0..SAMPLES {
            let mut q = JointVec::zeros(n);
            for (v, j) in q.iter_mut().zip(model.joints()) {
                let (lo, hi) = if j.kind.is_rotational() {
                    let pi = std::f64::consts::PI;
                    (j.lower.max(-pi), j.upper.min(pi))
                } else {
                    (j.lower, j.upper)
                };
                *v = rng.uniform(lo, hi);
            }
            forward_kinematics(model, data, &q);
            seeds.push((self.measure(&point.at(data), m).0, q));
        }
        seeds.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut min = seeds[0].0;
        let mut max = seeds[SAMPLES - 1].0;
        for (_, q) in seeds.iter().take(REFINED) {
            min = min.min(-self.refine(model, data, q, point, m, -1.0));
        }
        for (_, q) in seeds.iter().rev().take(REFINED) {
            max = max.max(self.refine(model, data, q, point, m, 1.0));
        }
        (Self::metres(min, m), Self::metres(max, m))
    }

    /// Gradient ascent of `sign · measure` from `q`, projected onto the
    /// limits, with a step halved until it improves; the best value of
    /// `sign · measure` reached.
    fn refine(
        &self,
        model: &Model,
        data: &mut Data,
        q: &JointVec,
        point: Carried,
        m: Measure,
        sign: f64,
    ) -> f64 {
        let n = model.dof();
        let mut q = *q;
        let value = |data: &mut Data, q: &JointVec| {
            forward_kinematics(model, data, q);
            sign * self.measure(&point.at(data), m).0
        };
        let mut f = value(data, &q);
        let mut step = 0.2;
        for _ in 0..400 {
            // `data` holds FK at q.
            let w = point.at(data);
            let c = self.measure(&w, m).1;
            let mut g = [0.0; MAX_DOF];
            // Only the joints before the point's body move it.
            for (i, j) in model.joints().iter().enumerate().take(point.body) {
                let dw = if j.kind.is_rotational() {
                    data.axes[i].cross(&(w - data.bodies[i + 1].pos))
                } else {
                    data.axes[i]
                };
                g[i] = sign * c.dot(&dw);
            }
            let norm = g[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm < 1e-12 {
                break;
            }
            let mut improved = false;
            while step > 1e-9 {
                let mut t = q;
                for i in 0..n {
                    t[i] += step * g[i] / norm;
                }
                clamp_into_limits(model, &mut t);
                let ft = value(data, &t);
                if ft > f {
                    q = t;
                    f = ft;
                    improved = true;
                    step *= 1.5;
                    break;
                }
                step *= 0.5;
            }
            if !improved {
                break;
            }
        }
        f
    }
}

/// The point of the line `p + t·a` closest to the line `r + s·b` (unit
/// directions); `p` where the lines are parallel.
fn closest_on_first(
    p: &Vector3<f64>,
    a: &Vector3<f64>,
    r: &Vector3<f64>,
    b: &Vector3<f64>,
) -> Vector3<f64> {
    let w = p - r;
    let ab = a.dot(b);
    let denom = 1.0 - ab * ab;
    if denom < 1e-12 {
        return *p;
    }
    let t = (ab * b.dot(&w) - a.dot(&w)) / denom;
    p + a * t
}
