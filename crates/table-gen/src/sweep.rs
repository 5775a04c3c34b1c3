//! The per-node strategy ladder.
//!
//! Every node is solved on its own, in a fixed order, so the rows do not
//! depend on the thread count, the wave size or the shard layout. For each
//! orientation, in `orient_id` order:
//!
//! 1. **straight_line** / **recovery** — the paper's method: RMRC along a
//!    straight line from the home configuration, with the manipulability
//!    recovery when the line meets a singularity or stalls;
//! 2. **neighbour_seed** — Levenberg–Marquardt from the solution of a
//!    nearby orientation of the same node already solved (the grid is dense,
//!    so a neighbour's `q` is a few steps away);
//! 3. **multi_home** — with the setting `home_lines` (older tables), RMRC from
//!    each of a few extra start configurations spread over joint space
//!    (farthest-point picks of seeded, collision-free configurations), which
//!    cover other shoulder, elbow and wrist branches;
//! 4. **lm_polish** — Levenberg–Marquardt from the closest miss so far, then
//!    from the home and each extra start. Without `home_lines`, the default,
//!    these polishes alone reach what the lines of step 3 did (the rows
//!    within ±4 on the coarse presets) for about a quarter fewer steps.
//!
//! On an arm whose last three joints form a spherical wrist (their axes meet
//! in one point, fixed in the TCP frame), a target the straight line misses
//! gets the later rungs only if the joints before the wrist can carry the
//! wrist centre to where the target puts it: a search on the centre's
//! position alone ([`graspmap_kinematics::SphericalWrist`]) from the
//! solutions of the target's solved neighbours, the home, the extra homes and
//! eight seeded configurations (`seeds::WRIST_STARTS`). Each of its
//! iterations is a fraction of one on the whole pose, and on the PR2 and TIAGo
//! most of the targets no rung reaches fail it (`docs/benchmarks.md`).
//!
//! With four joints before the wrist (the PR2's and TIAGo's shoulder and
//! elbow), every configuration that reaches the target lies on curves, the
//! self-motion of the elbow about the shoulder–wrist line, along which the
//! wrist has a closed form. So from each start that carried the centre into
//! place the target's curve is walked (**self_motion**,
//! [`graspmap_kinematics::SelfMotion`]), each step's wrist solutions checked
//! against the tolerances, the limits, the floor and self-collision, and the
//! first that passes is the row's. A target whose walks find nothing gets the
//! neighbour passes below (its neighbours solved later) and no other rung: on
//! the coarse presets the walk reaches 304 TIAGo rows that the whole ladder
//! missed and misses 26 that it reached (`docs/benchmarks.md`).
//!
//! Before the ladder, checks that hold for every configuration reject
//! a target without solving: one outside the chain's reach bounds
//! ([`ReachBounds`]: where the target puts points of the last two joint
//! axes, against the ranges the chain can give them) or, on an arm with a
//! spherical wrist, one whose wrist centre lies outside the map of where the
//! joints before the wrist can put it ([`WristMap`]) is `out_of_reach`; one
//! whose tool body (the last link, placed by the target TCP pose itself)
//! would lie below the floor is `floor_collision`; one whose tool body would
//! meet a shape that no joint moves (the base link's, or one of the first
//! link's on the first joint's axis) is `self_collision`
//! ([`check_self_at_tcp`]).
//!
//! Then up to `neighbour_passes` sweeps over the orientations still
//! unsolved retry step 2 with every solved neighbour, including those solved
//! later in the first pass. Last, **node_seed**: each orientation still
//! unsolved is polished from up to `node_seeds` solutions of the node spread
//! over joint space (farthest-point picks), which reach the other branches
//! of a redundant arm that the nearest orientations' solutions share. Nodes
//! farther from the arm base origin than the chain's reach bound are
//! rejected without solving (`out_of_reach`).
//!
//! Every polish holds a joint at a limit out of a step that would push it
//! further out ([`LmOptions::hold_limits`]): on a 171,072-pose Panda run
//! that added 4,345 reachable rows (84,024 → 88,369), 4,224 of them rows
//! that had been `joint_limit`. The held joints are carried over from one
//! iteration to the next while they sit at their limits, and let go by the
//! sign of their multiplier ([`LmOptions::warm_holds`], setting
//! `lm_warm_holds`): one solve per iteration where a joint rests on its
//! limit, instead of the free solve that finds it pushing out and the solve
//! without it.

use graspmap_kinematics::rmrc::clamp_into_limits;
use graspmap_kinematics::{
    Contact, Data, JointVec, LmOptions, MapResolution, Model, Outcome, Pose, ReachBounds,
    RmrcOptions, RmrcStart, SphericalWrist, Stop, WristMap, check_floor_at_tcp, check_self_at_tcp,
    forward_kinematics, levenberg_marquardt, manipulability, rmrc_from,
};
use graspmap_table::{GraspRow, Node, Sampling, Status, strategy};

use crate::seeds::{WristProbe, WristSearch, extra_homes, joint_distance2, orientation_neighbours};
use crate::settings::SolverSettings;

/// Everything a worker needs to solve nodes; shared by reference.
#[derive(Debug)]
pub struct Sweeper<'a> {
    model: &'a Model,
    sampling: &'a Sampling,
    home: JointVec,
    homes: Vec<JointVec>,
    // The home and the extra homes (with `home_lines`) with their
    // manipulability recovery done once (it does not depend on the target).
    home_start: RmrcStart,
    home_starts: Vec<RmrcStart>,
    /// For each orientation, the nearest others of the same node.
    neighbours: Vec<Vec<u32>>,
    reach: f64,
    shell: Option<ReachBounds>,
    /// The wrist centre and the map of where it can be.
    centre_map: Option<(SphericalWrist, WristMap)>,
    wrist: Option<WristProbe>,
    rmrc: RmrcOptions,
    lm: LmOptions,
    settings: SolverSettings,
}

struct Solved {
    out: Outcome,
    strategy: &'static str,
    steps: u32,
}

impl<'a> Sweeper<'a> {
    /// Prepares a sweep of `sampling` on `model` from `home`.
    pub fn new(
        model: &'a Model,
        home: &[f64],
        sampling: &'a Sampling,
        settings: &SolverSettings,
    ) -> Self {
        let homes = extra_homes(model, home, settings.extra_homes as usize);
        let neighbours = orientation_neighbours(sampling, settings.neighbours as usize);
        let rmrc = settings.rmrc();
        let home_start = RmrcStart::new(model, home, &rmrc);
        let home_starts = if settings.home_lines {
            homes
                .iter()
                .map(|h| RmrcStart::new(model, h, &rmrc))
                .collect()
        } else {
            Vec::new()
        };
        let spherical = SphericalWrist::of(model);
        let wrist = spherical
            .clone()
            .filter(|_| settings.wrist_probe && settings.ladder)
            .map(|w| {
                WristProbe::new(
                    model,
                    w,
                    home,
                    &homes,
                    rmrc.tol_pos,
                    rmrc.tol_rot,
                    settings.self_motion,
                )
            });
        let centre_map = spherical.filter(|_| settings.wrist_map).and_then(|w| {
            let tol = w.centre_tolerance(rmrc.tol_pos, rmrc.tol_rot);
            let resolution = if settings.wrist_map_fine {
                MapResolution::Fine
            } else {
                MapResolution::Coarse
            };
            WristMap::with_resolution(model, &w, tol, resolution).map(|m| (w, m))
        });
        Self {
            model,
            sampling,
            centre_map,
            wrist,
            home: JointVec::from_slice(home),
            homes,
            home_start,
            home_starts,
            neighbours,
            reach: model.reach_bound(),
            shell: if settings.reach_shell {
                ReachBounds::new(model)
            } else {
                None
            },
            rmrc,
            lm: settings.lm(),
            settings: settings.clone(),
        }
    }

    /// The extra start configurations of the multi-home step.
    pub fn homes(&self) -> &[JointVec] {
        &self.homes
    }

    /// Solves every orientation of `node`; rows in `orient_id` order.
    pub fn solve_node(&self, data: &mut Data, node: &Node) -> Vec<GraspRow> {
        let n = self.sampling.orientation_count() as usize;
        let poses: Vec<_> = (0..n as u32)
            .map(|o| {
                self.sampling
                    .pose_at(node, o)
                    .expect("orientation id in range")
            })
            .collect();
        let p = node.position;
        if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() > self.reach {
            return poses.iter().map(GraspRow::out_of_reach).collect();
        }
        let targets: Vec<Pose> = poses
            .iter()
            .map(|pose| {
                let q = pose.rotation;
                Pose::from_quaternion([q.x, q.y, q.z, q.w], pose.position())
            })
            .collect();
        let mut state = NodeState::new(n);
        self.first_passes(data, &targets, &mut state);
        if self.settings.ladder {
            self.neighbour_passes(data, &targets, &mut state);
            if self.settings.node_seeds > 0 {
                self.node_seed_pass(data, &targets, &mut state);
            }
        }
        let mut rows = state.into_rows(&poses);
        for (row, target) in rows.iter_mut().zip(&targets) {
            self.round_row(data, target, row);
        }
        rows
    }

    /// The first step of the ladder at every orientation, after the rejections that need no
    /// solver: outside the reach shell, or colliding for every q (targets whose last bodies would
    /// be below the floor or in a shape no joint moves: status floor_collision or
    /// self_collision, steps 0, the residuals of the home configuration).
    fn first_passes(&self, data: &mut Data, targets: &[Pose], state: &mut NodeState) {
        let home_tcp = *forward_kinematics(self.model, data, &self.home);
        let (tol_pos, tol_rot) = (self.rmrc.tol_pos, self.rmrc.tol_rot);
        for (o, target) in targets.iter().enumerate() {
            let outside_shell = self
                .shell
                .as_ref()
                .is_some_and(|shell| !shell.admits(target, tol_pos, tol_rot));
            let outside_map = || {
                self.centre_map
                    .as_ref()
                    .is_some_and(|(wrist, map)| !map.admits(&wrist.centre(target)))
            };
            if outside_shell || outside_map() {
                state.rest[o] = Rest::Nothing;
                state.outside[o] = true;
                // A placeholder: the row becomes `GraspRow::out_of_reach`.
                state.misses.push((floor_miss(&self.home, 0.0, 0.0), 0));
                continue;
            }
            let stop = if check_floor_at_tcp(self.model, target, tol_pos, tol_rot) != Contact::Free
            {
                Some(Stop::FloorCollision)
            } else if check_self_at_tcp(self.model, target, tol_pos, tol_rot) != Contact::Free {
                Some(Stop::SelfCollision)
            } else {
                None
            };
            if let Some(stop) = stop {
                state.rest[o] = Rest::Nothing;
                let (pos_err, rot_err) = home_tcp.distance(target);
                let miss = Outcome {
                    stop,
                    ..floor_miss(&self.home, pos_err, rot_err)
                };
                state.misses.push((miss, 0));
                continue;
            }
            let (s, miss) = self.first_pass(
                data,
                target,
                o,
                &state.solved,
                &mut state.tried[o],
                &mut state.rest[o],
                &mut state.walked,
            );
            state.solved[o] = s;
            state.misses.push(miss);
        }
    }

    /// The neighbour step of the ladder, repeated while it solves something (at most
    /// `neighbour_passes` times): each unsolved orientation seeded by its neighbours' solutions.
    fn neighbour_passes(&self, data: &mut Data, targets: &[Pose], state: &mut NodeState) {
        for _ in 0..self.settings.neighbour_passes {
            let mut changed = false;
            for (o, target) in targets.iter().enumerate() {
                if state.solved[o].is_some() || state.rest[o] == Rest::Nothing {
                    continue;
                }
                let (s, spent) = self.seeded_by_neighbours(
                    data,
                    target,
                    o,
                    &state.solved,
                    usize::MAX,
                    &mut state.tried[o],
                );
                state.misses[o].1 += spent;
                if let Some(s) = s {
                    state.solved[o] = Some(Solved {
                        steps: state.misses[o].1,
                        ..s
                    });
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }

    /// The node-seed step of the ladder: Levenberg–Marquardt from a spread of the node's
    /// solutions to each orientation still unsolved.
    fn node_seed_pass(&self, data: &mut Data, targets: &[Pose], state: &mut NodeState) {
        let seeds = spread(self.model, &state.solved, self.settings.node_seeds as usize);
        for (o, target) in targets.iter().enumerate() {
            if state.solved[o].is_some() || state.rest[o] != Rest::Ladder {
                continue;
            }
            for &k in &seeds {
                let seed = &state.solved[k]
                    .as_ref()
                    .expect("a solved orientation")
                    .out
                    .q;
                let out = levenberg_marquardt(self.model, data, seed, target, &self.lm);
                state.misses[o].1 += out.steps;
                if out.converged {
                    state.solved[o] = Some(Solved {
                        out,
                        strategy: strategy::NODE_SEED,
                        steps: state.misses[o].1,
                    });
                    break;
                }
            }
        }
    }

    /// Rounds a row's floats to the precision the table stores
    /// (`docs/table-format.md`, section 5): `q` to [`Q_BITS`] significant
    /// bits, clamped into the limits, with `pos_err`, `rot_err` and
    /// `manipulability` those of the rounded `q`; then all three to
    /// [`DIAGNOSTIC_BITS`]. A reachable row whose rounded `q` or residuals
    /// would leave the tolerance keeps its values unrounded.
    fn round_row(&self, data: &mut Data, target: &Pose, row: &mut GraspRow) {
        let (tol_pos, tol_rot) = (self.rmrc.tol_pos, self.rmrc.tol_rot);
        if let Some(q) = &row.q {
            let mut r = JointVec::from_slice(q);
            for v in r.iter_mut() {
                *v = round_mantissa(*v, Q_BITS);
            }
            clamp_into_limits(self.model, &mut r);
            let (pos_err, rot_err) = forward_kinematics(self.model, data, &r).distance(target);
            if pos_err <= tol_pos && rot_err <= tol_rot {
                // Near a singularity the manipulability moves by more than the
                // rounding of q: it is that of the stored q.
                row.manipulability = Some(manipulability(self.model, data, &r));
                row.q = Some(r.to_vec());
                row.pos_err = Some(pos_err);
                row.rot_err = Some(rot_err);
            }
        }
        let reached = row.q.is_some();
        let round = |v: &mut Option<f64>, tol: f64| {
            if let Some(x) = *v {
                let r = round_mantissa(x, DIAGNOSTIC_BITS);
                if !(reached && x <= tol && r > tol) {
                    *v = Some(r);
                }
            }
        };
        round(&mut row.pos_err, tol_pos);
        round(&mut row.rot_err, tol_rot);
        round(&mut row.manipulability, f64::INFINITY);
    }

    /// Steps 1–4 for one orientation: the solution, if any, and the closest
    /// miss with the steps spent. `rest` says what the later passes may still
    /// try when the wrist-centre test or the self-motion walk ended the first
    /// pass early.
    fn first_pass(
        &self,
        data: &mut Data,
        target: &Pose,
        o: usize,
        solved: &[Option<Solved>],
        tried: &mut u64,
        rest: &mut Rest,
        walked: &mut Vec<[f64; 4]>,
    ) -> (Option<Solved>, (Outcome, u32)) {
        let out = rmrc_from(self.model, data, &self.home_start, target, &self.rmrc);
        let mut steps = out.steps;
        if out.converged {
            let strategy = if out.recovered {
                strategy::RECOVERY
            } else {
                strategy::STRAIGHT_LINE
            };
            return (
                Some(Solved {
                    out,
                    strategy,
                    steps,
                }),
                (out, steps),
            );
        }
        // The reported status of a miss is the paper's straight line's.
        let paper = out;
        if !self.settings.ladder {
            return (None, (paper, steps));
        }
        if let Some(wrist) = &self.wrist {
            let seeds = self.neighbours[o]
                .iter()
                .filter_map(|&k| solved[k as usize].as_ref().map(|s| &s.out.q));
            match wrist.search(self.model, data, seeds, target, walked) {
                WristSearch::Unreached => {
                    *rest = Rest::Nothing;
                    return (None, (paper, steps));
                }
                WristSearch::Found(out) => {
                    steps += out.steps;
                    let s = Solved {
                        out,
                        strategy: strategy::SELF_MOTION,
                        steps,
                    };
                    return (Some(s), (paper, steps));
                }
                WristSearch::Missed(walked) => {
                    steps += walked;
                    *rest = Rest::NeighbourPasses;
                    return (None, (paper, steps));
                }
                WristSearch::Reached => {}
            }
        }
        let (s, spent) = self.seeded_by_neighbours(data, target, o, solved, o, tried);
        steps += spent;
        if let Some(s) = s {
            return (Some(Solved { steps, ..s }), (paper, steps));
        }
        let mut closest = out;
        for h in &self.home_starts {
            let out = rmrc_from(self.model, data, h, target, &self.rmrc);
            steps += out.steps;
            if out.converged {
                return (
                    Some(Solved {
                        out,
                        strategy: strategy::MULTI_HOME,
                        steps,
                    }),
                    (paper, steps),
                );
            }
            if miss_size(&out) < miss_size(&closest) {
                closest = out;
            }
        }
        // Polish the closest miss, then converge directly from the home and
        // each extra start (no path: the straight lines from there failed).
        let starts = std::iter::once(&closest.q)
            .chain(std::iter::once(&self.home))
            .chain(self.homes.iter());
        for start in starts {
            let out = levenberg_marquardt(self.model, data, start, target, &self.lm);
            steps += out.steps;
            if out.converged {
                return (
                    Some(Solved {
                        out,
                        strategy: strategy::LM_POLISH,
                        steps,
                    }),
                    (paper, steps),
                );
            }
        }
        (None, (paper, steps))
    }

    /// Levenberg–Marquardt from the solutions of the nearest solved
    /// orientations with index below `before`; the solution, if any, and the
    /// iterations spent.
    fn seeded_by_neighbours(
        &self,
        data: &mut Data,
        target: &Pose,
        o: usize,
        solved: &[Option<Solved>],
        before: usize,
        tried: &mut u64,
    ) -> (Option<Solved>, u32) {
        let mut steps = 0;
        for (slot, &k) in self.neighbours[o].iter().enumerate() {
            let k = k as usize;
            // A neighbour's solution never changes once found, and the
            // polish is deterministic: a seed tried once is not tried again.
            // (Only the first 64 neighbours are tracked.)
            let bit = if slot < 64 { 1u64 << slot } else { 0 };
            if k >= before || *tried & bit != 0 {
                continue;
            }
            let Some(seed) = &solved[k] else { continue };
            *tried |= bit;
            let out = levenberg_marquardt(self.model, data, &seed.out.q, target, &self.lm);
            steps += out.steps;
            if out.converged {
                let s = Solved {
                    out,
                    strategy: strategy::NEIGHBOUR_SEED,
                    steps,
                };
                return (Some(s), steps);
            }
        }
        (None, steps)
    }
}

/// Significant bits of the mantissa kept in `q` (52 in a full `f64`): a
/// relative rounding error of at most 2⁻³³, under 1e-9 rad within ±2π.
pub const Q_BITS: u32 = 32;

/// Significant bits kept in `pos_err`, `rot_err` and `manipulability`: a
/// relative rounding error of at most 2⁻²¹ (about 5e-7).
pub const DIAGNOSTIC_BITS: u32 = 20;

/// `x` rounded to nearest with `bits` explicit mantissa bits (ties away
/// from zero); zeros, subnormals, infinities and NaN unchanged.
pub fn round_mantissa(x: f64, bits: u32) -> f64 {
    if bits >= 52 || !x.is_normal() {
        return x;
    }
    let drop = 52 - bits;
    let b = x.to_bits();
    // Adding half of the dropped part carries into the kept bits (and, at a
    // power of two, into the exponent) exactly as rounding to nearest does.
    let r = (b + (1u64 << (drop - 1))) & !((1u64 << drop) - 1);
    f64::from_bits(r)
}

/// What the ladder may still try on an orientation its first pass did not solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rest {
    /// Every later rung.
    Ladder,
    /// The neighbour passes only.
    NeighbourPasses,
    /// No rung.
    Nothing,
}

/// The ladder's progress over the orientations of one node.
struct NodeState {
    /// Per orientation, its solution once found.
    solved: Vec<Option<Solved>>,
    /// Per orientation, the last miss and the steps spent on it so far.
    misses: Vec<(Outcome, u32)>,
    /// Per orientation, the rungs left to it: none when rejected before solving (outside the
    /// reach shell, or colliding) or after the straight line by the wrist-centre test, the
    /// neighbour passes alone when its self-motion walks found nothing.
    rest: Vec<Rest>,
    /// Per orientation, which of its neighbours' solutions were tried as seeds.
    tried: Vec<u64>,
    /// Outside the reach shell.
    outside: Vec<bool>,
    /// Scratch of the self-motion walks: the points of the curves walked for one target.
    walked: Vec<[f64; 4]>,
}

impl NodeState {
    fn new(n: usize) -> NodeState {
        NodeState {
            solved: (0..n).map(|_| None).collect(),
            misses: Vec::with_capacity(n),
            rest: vec![Rest::Ladder; n],
            tried: vec![0u64; n],
            outside: vec![false; n],
            walked: Vec::new(),
        }
    }

    /// The node's rows (before rounding), one per pose in order.
    fn into_rows(self, poses: &[graspmap_table::Pose]) -> Vec<GraspRow> {
        poses
            .iter()
            .zip(self.solved)
            .zip(self.misses)
            .zip(self.outside)
            .map(|(((pose, s), (miss, miss_steps)), outside)| {
                let base = GraspRow::out_of_reach(pose);
                if outside {
                    return base;
                }
                match s {
                    Some(s) => GraspRow {
                        status: Status::Reached,
                        strategy: Some(s.strategy.to_owned()),
                        q: Some(s.out.q.to_vec()),
                        manipulability: Some(s.out.manipulability),
                        pos_err: Some(s.out.pos_err),
                        rot_err: Some(s.out.rot_err),
                        steps: s.steps,
                        recovered: s.out.recovered,
                        ..base
                    },
                    None => GraspRow {
                        status: status_of(miss.stop),
                        pos_err: Some(miss.pos_err),
                        rot_err: Some(miss.rot_err.min(std::f64::consts::PI)),
                        steps: miss_steps,
                        recovered: miss.recovered,
                        ..base
                    },
                }
            })
            .collect()
    }
}

/// The outcome recorded for a target rejected by the floor check at the TCP.
fn floor_miss(home: &JointVec, pos_err: f64, rot_err: f64) -> Outcome {
    Outcome {
        q: *home,
        converged: false,
        steps: 0,
        pos_err,
        rot_err,
        manipulability: 0.0,
        min_manipulability: 0.0,
        recovered: false,
        stop: Stop::FloorCollision,
    }
}

fn miss_size(o: &Outcome) -> f64 {
    o.pos_err + 0.1 * o.rot_err
}

/// The table status of a solver stop.
pub fn status_of(stop: Stop) -> Status {
    match stop {
        Stop::Reached => Status::Reached,
        Stop::JointLimit => Status::JointLimit,
        Stop::Singular => Status::Singular,
        Stop::FloorCollision => Status::FloorCollision,
        Stop::SelfCollision => Status::SelfCollision,
        Stop::NotConverged => Status::NotConverged,
    }
}

/// Up to `count` indices of solved orientations whose solutions spread over
/// joint space: the lowest solved index, then repeatedly the one farthest
/// from those picked (ties to the lower index). Deterministic in `solved`.
fn spread(model: &Model, solved: &[Option<Solved>], count: usize) -> Vec<usize> {
    let found: Vec<usize> = (0..solved.len()).filter(|&o| solved[o].is_some()).collect();
    let q = |o: usize| &solved[o].as_ref().expect("solved").out.q;
    let mut picked = Vec::with_capacity(count);
    let Some(&first) = found.first() else {
        return picked;
    };
    picked.push(first);
    let mut nearest: Vec<f64> = found
        .iter()
        .map(|&o| joint_distance2(model, q(o), q(first)))
        .collect();
    while picked.len() < count {
        let (i, d) = nearest
            .iter()
            .enumerate()
            .fold((0, 0.0), |b, (i, &d)| if d > b.1 { (i, d) } else { b });
        if d <= 0.0 {
            break;
        }
        let c = found[i];
        picked.push(c);
        for (k, &o) in found.iter().enumerate() {
            nearest[k] = nearest[k].min(joint_distance2(model, q(o), q(c)));
        }
    }
    picked
}

#[cfg(test)]
mod tests {
    use super::*;
    use graspmap_kinematics::sample::SplitMix64;

    #[test]
    fn a_rounded_row_near_a_singularity_stores_the_manipulability_of_its_q() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5");
        let src = graspmap_robot::Robot::from_dir(&dir).unwrap();
        let sampling = crate::presets::resolve(&src, "coarse", &Default::default()).unwrap();
        let model = &src.arm;
        let sweeper = Sweeper::new(model, src.home(), &sampling, &SolverSettings::default());
        let mut data = model.new_data();
        // The wrist nearly aligned (q5 ≈ 0, w of order 1e-9) with the other joints far from
        // zero, so that rounding them moves w by far more than its own 20-bit rounding.
        let q = [2.9, -2.7, 2.8, -2.9, 3e-7, 2.95];
        let target = *forward_kinematics(model, &mut data, &q);
        let w0 = manipulability(model, &mut data, &q);
        assert!(w0 > 0.0 && w0 < 1e-7, "{w0}");
        let node = sampling.grid.node(0).unwrap();
        let pose = sampling.pose_at(&node, 0).unwrap();
        let mut row = GraspRow {
            status: Status::Reached,
            strategy: Some(strategy::STRAIGHT_LINE.to_owned()),
            q: Some(q.to_vec()),
            manipulability: Some(w0),
            pos_err: Some(0.0),
            rot_err: Some(0.0),
            ..GraspRow::out_of_reach(&pose)
        };
        sweeper.round_row(&mut data, &target, &mut row);
        let stored_q = row.q.clone().unwrap();
        assert_ne!(stored_q, q.to_vec(), "q is rounded");
        let w = manipulability(model, &mut data, &stored_q);
        let stored = row.manipulability.unwrap();
        assert!(
            (w - stored).abs() <= 1e-6 * w,
            "stored {stored:e}, at the stored q {w:e}"
        );
        let (dp, dr) = forward_kinematics(model, &mut data, &stored_q).distance(&target);
        assert_eq!(
            (row.pos_err, row.rot_err),
            (
                Some(round_mantissa(dp, DIAGNOSTIC_BITS)),
                Some(round_mantissa(dr, DIAGNOSTIC_BITS))
            )
        );
    }

    #[test]
    fn spread_picks_the_first_solution_then_the_farthest_ones() {
        let r = graspmap_robot::Robot::from_dir(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5"),
        )
        .unwrap();
        let model = &r.arm;
        let solution = |x: f64| {
            Some(Solved {
                out: Outcome {
                    q: JointVec::from_slice(&[x, 0.0, 0.0, 0.0, 0.0, 0.0]),
                    ..floor_miss(&JointVec::from_slice(&[0.0; 6]), 0.0, 0.0)
                },
                strategy: strategy::STRAIGHT_LINE,
                steps: 0,
            })
        };
        // Joint 1 at 0.1, 0.2, 3.0, 1.5 and -3.0. From 0.1 the farthest is
        // -3.0 (3.1 rad); 3.0 is then 0.28 rad from it (wrapped), so 1.5
        // (1.4 rad from 0.1) comes next.
        let solved = vec![
            None,
            solution(0.1),
            solution(0.2),
            solution(3.0),
            None,
            solution(1.5),
            solution(-3.0),
        ];
        assert_eq!(spread(model, &solved, 3), vec![1, 6, 5]);
        assert_eq!(spread(model, &solved, 1), vec![1]);
        // Stops when every solution is picked or a duplicate of one.
        let twins = vec![solution(0.5), solution(0.5), solution(1.0)];
        assert_eq!(spread(model, &twins, 6), vec![0, 2]);
        assert!(spread(model, &[None, None], 4).is_empty());
    }

    #[test]
    fn mantissa_rounding_matches_f32_and_its_error_bound() {
        let mut rng = SplitMix64::new(9);
        for _ in 0..100_000 {
            let x = (rng.next_f64() - 0.5) * 10f64.powi(rng.below(12) as i32 - 6);
            // 23 bits is f32's mantissa: the same value as the hardware's
            // conversion, except at exact ties (ties to even there).
            let r = round_mantissa(x, 23);
            let f = x as f32 as f64;
            let tie = (x - f).abs() == (r - x).abs() && r != f;
            assert!(r == f || tie, "{x:e}: {r:e} vs f32 {f:e}");
            for bits in [Q_BITS, DIAGNOSTIC_BITS] {
                let r = round_mantissa(x, bits);
                assert!((r - x).abs() <= x.abs() * 2f64.powi(-(bits as i32) - 1));
                assert_eq!(r.to_bits() & ((1u64 << (52 - bits)) - 1), 0);
            }
        }
        // Ties away from zero, carries into the exponent, specials unchanged.
        assert_eq!(
            round_mantissa(1.0 + 2f64.powi(-33), 32),
            1.0 + 2f64.powi(-32)
        );
        assert_eq!(
            round_mantissa(-(1.0 + 2f64.powi(-33)), 32),
            -(1.0 + 2f64.powi(-32))
        );
        assert_eq!(round_mantissa(2.0 - 2f64.powi(-40), 32), 2.0);
        for x in [0.0, -0.0, f64::INFINITY, f64::MIN_POSITIVE / 4.0] {
            assert_eq!(round_mantissa(x, 20).to_bits(), x.to_bits());
        }
        assert!(round_mantissa(f64::NAN, 20).is_nan());
    }
}
