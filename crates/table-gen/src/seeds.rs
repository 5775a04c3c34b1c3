//! Where the ladder starts from and what it seeds with: the extra homes of the multi-home rung,
//! each orientation's nearest others, and the wrist-centre test that spares the heavier rungs a
//! target no configuration reaches.

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{
    Contact, Data, JointVec, Model, Outcome, Pose, SelfMotion, SelfMotionOptions, SphericalWrist,
    Stop, WristOptions, check_collisions, forward_kinematics, jacobian,
};
use graspmap_table::Sampling;

/// `count` collision-free configurations spread over joint space: from 2,000
/// seeded candidates within the limits (rotations within ±π), repeatedly the
/// one farthest (in wrapped joint distance) from home and the ones picked.
pub(crate) fn extra_homes(model: &Model, home: &[f64], count: usize) -> Vec<JointVec> {
    if count == 0 {
        return Vec::new();
    }
    let mut rng = SplitMix64::new(0x6772_6173_706d_6170); // "graspmap"
    let mut data = model.new_data();
    let mut candidates = Vec::new();
    for _ in 0..2000 {
        let q = random_configuration(model, &mut rng, 1.0);
        forward_kinematics(model, &mut data, &q);
        if check_collisions(model, &data) == Contact::Free {
            candidates.push(JointVec::from_slice(&q));
        }
    }
    let dist = |a: &[f64], b: &[f64]| joint_distance2(model, a, b);
    let mut picked: Vec<JointVec> = Vec::new();
    let mut nearest: Vec<f64> = candidates.iter().map(|c| dist(c, home)).collect();
    while picked.len() < count && !candidates.is_empty() {
        let (i, _) = nearest
            .iter()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &d)| if d > b.1 { (i, d) } else { b },
            );
        let c = candidates[i];
        for (k, cand) in candidates.iter().enumerate() {
            nearest[k] = nearest[k].min(dist(cand, &c));
        }
        picked.push(c);
    }
    picked
}

/// The squared joint-space distance of `a` and `b`, rotations wrapped
/// into [0, π] (rad², or m² for prismatic joints).
pub(crate) fn joint_distance2(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(model.joints())
        .map(|((x, y), j)| {
            let mut d = (x - y).abs();
            if j.kind.is_rotational() {
                d %= 2.0 * std::f64::consts::PI;
                d = d.min(2.0 * std::f64::consts::PI - d);
            }
            d * d
        })
        .sum()
}

/// For each orientation id, the `k` nearest other orientations of the same
/// node by rotation angle. The angle between two orientations of one node
/// does not depend on the node (both schemes are node-frame relative or
/// absolute), so node 0 stands for all.
pub(crate) fn orientation_neighbours(sampling: &Sampling, k: usize) -> Vec<Vec<u32>> {
    let n = sampling.orientation_count() as u32;
    let Some(node) = sampling.grid.node(0) else {
        return vec![Vec::new(); n as usize];
    };
    let rots: Vec<_> = (0..n)
        .map(|o| {
            sampling
                .pose_at(&node, o)
                .expect("orientation id in range")
                .rotation
        })
        .collect();
    (0..n as usize)
        .map(|a| {
            let mut others: Vec<(f64, u32)> = (0..n as usize)
                .filter(|&b| b != a)
                .map(|b| {
                    let (p, q) = (&rots[a], &rots[b]);
                    let dot = (p.x * q.x + p.y * q.y + p.z * q.z + p.w * q.w)
                        .abs()
                        .min(1.0);
                    (2.0 * dot.acos(), b as u32)
                })
                .collect();
            others.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            others.into_iter().take(k).map(|(_, b)| b).collect()
        })
        .collect()
}

/// Seeded configurations the wrist-centre test starts from besides the home, the extra homes and
/// the solutions of the target's solved neighbours.
pub(crate) const WRIST_STARTS: usize = 8;

/// The wrist-centre test of an arm with a spherical wrist ([`SphericalWrist`]): a target whose
/// wrist centre the joints before the wrist reach from none of the starts gets no rung after the
/// straight line. With four joints before the wrist, the test goes on to walk the target's
/// self-motion ([`SelfMotion`]) from each start that reached the centre.
#[derive(Debug)]
pub(crate) struct WristProbe {
    wrist: SphericalWrist,
    starts: Vec<JointVec>,
    opts: WristOptions,
    /// The self-motion walked after the centre is reached, when the settings ask for it.
    motion: Option<SelfMotion>,
    /// The solver tolerances (m, rad), which a configuration the walk offers must meet.
    tol: (f64, f64),
}

/// What [`WristProbe::search`] found.
pub(crate) enum WristSearch {
    /// The wrist centre was reached from no start.
    Unreached,
    /// A configuration on the target's self-motion within the tolerances and the limits, free
    /// of the floor and of self-collision; its `steps` are the points walked.
    Found(Outcome),
    /// The centre was reached, and no walk was asked for (or the arm has more than four joints
    /// before its wrist).
    Reached,
    /// The centre was reached, and the walks found no configuration (the points walked).
    Missed(u32),
}

impl WristProbe {
    /// The test for `model`, whose spherical wrist is `wrist`; it walks the self-motion when
    /// `walk` is set and the wrist has four joints before it. The starts: `home`, `homes` and
    /// [`WRIST_STARTS`] seeded configurations within the limits. A TCP within `tol_pos` (m) and
    /// `tol_rot` (rad) of a target puts the wrist centre within `tol_pos + tol_rot·|W|` of the
    /// target's (`W` in the TCP frame), so that, with the axes' own gap, is the test's tolerance.
    pub(crate) fn new(
        model: &Model,
        wrist: SphericalWrist,
        home: &[f64],
        homes: &[JointVec],
        tol_pos: f64,
        tol_rot: f64,
        walk: bool,
    ) -> WristProbe {
        let mut rng = SplitMix64::new(0x6772_6173_7077_7273); // "graspwrs"
        let starts = std::iter::once(JointVec::from_slice(home))
            .chain(homes.iter().copied())
            .chain(
                (0..WRIST_STARTS)
                    .map(|_| JointVec::from_slice(&random_configuration(model, &mut rng, 1.0))),
            )
            .collect();
        let opts = WristOptions {
            tol: wrist.centre_tolerance(tol_pos, tol_rot),
            stall_iters: 4,
            ..WristOptions::default()
        };
        WristProbe {
            // With three joints before the wrist the curves are points: no walk, the ladder.
            motion: if walk && wrist.joints() == 4 {
                SelfMotion::new(model, &wrist)
            } else {
                None
            },
            wrist,
            starts,
            opts,
            tol: (tol_pos, tol_rot),
        }
    }

    /// The test on `target`, from the joints before the wrist of `seeds` (the solutions of solved
    /// neighbours, tried first) and of the starts; with the walk, from each start that carried
    /// the centre into place, the self-motion walked until a configuration is found. `walked`
    /// is scratch (cleared first): the points of the curves walked, so that a start on one is
    /// not walked again.
    pub(crate) fn search<'s>(
        &'s self,
        model: &Model,
        data: &mut Data,
        seeds: impl IntoIterator<Item = &'s JointVec>,
        target: &Pose,
        walked: &mut Vec<[f64; 4]>,
    ) -> WristSearch {
        let Some(motion) = &self.motion else {
            return if self.admits(model, data, seeds, target) {
                WristSearch::Reached
            } else {
                WristSearch::Unreached
            };
        };
        let place = self.wrist.centre(target);
        let (tol_pos, tol_rot) = self.tol;
        // On the curve the orientation is exact and the TCP misses by the centre's own error.
        let opts = SelfMotionOptions {
            tol: 0.5 * tol_pos,
            ..SelfMotionOptions::default()
        };
        let mut accept = |data: &mut Data, q: &JointVec| {
            let (p, r) = forward_kinematics(model, data, q).distance(target);
            p <= tol_pos && r <= tol_rot && check_collisions(model, data) == Contact::Free
        };
        walked.clear();
        let (mut reached, mut steps) = (false, 0);
        for s in seeds.into_iter().chain(&self.starts) {
            let r = self.wrist.reach(model, data, s, &place, &self.opts);
            if !r.reached {
                continue;
            }
            reached = true;
            let walk = motion.search(model, data, &r.q, target, &opts, walked, &mut accept);
            steps += walk.steps;
            if let Some(q) = walk.found {
                jacobian(model, data, &q);
                let out = Outcome::at_rest(model, data, q, target, steps, Stop::Reached);
                return WristSearch::Found(out);
            }
        }
        if reached {
            WristSearch::Missed(steps)
        } else {
            WristSearch::Unreached
        }
    }

    /// Whether the wrist centre of `target` is reached from the first joints of `seeds` (the
    /// solutions of solved neighbours, tried first) or of the starts.
    pub(crate) fn admits<'s>(
        &'s self,
        model: &Model,
        data: &mut Data,
        seeds: impl IntoIterator<Item = &'s JointVec>,
        target: &Pose,
    ) -> bool {
        let place = self.wrist.centre(target);
        let starts = seeds.into_iter().chain(&self.starts);
        self.wrist
            .reaches_from(model, data, starts, &place, &self.opts)
            .0
    }
}
