//! Stage 2 of a query: candidate base poses for one grasp and phase, and their exact scores.
//!
//! [`gather`] puts the hand on the table's rings of nodes near its height at the approach
//! directions of the table's α samples (see the [cx](crate::cx) module doc), into a
//! [`CandidatePool`] for the [ranker](crate::rank). In the paper scheme (the *fast path*) the
//! hand lands exactly on a node of a ring and an α sample, so one bit test and a precomputed β
//! run answer each candidate; a rotationally symmetric table answers by rings (a ring's nodes
//! turn onto any pan), any other by each node of the ring, one [`ApproachFan`] per node pan. A
//! ring (at one pan) then waits as one [`RingGroup`] under a lower bound of its candidates' keys
//! until the ranking reaches it ([`expand_ring`]). In the uniform scheme every generated base
//! pose is looked up at once ([`generate`]). [`score_exactly`] gives the exact
//! [`Candidate`]: the full look-up of each phase, as a returned pose is re-verified.

use nalgebra::{Isometry3, Vector2};

use crate::context::Context;
use crate::geometry::{BasePose, wrap_angle};
use crate::index::{Lookup, Ring};
use crate::options::Weights;
use crate::plan::Phase;
use crate::rank::{Bounded, Expand, Keyed, Scored};
use crate::tally::Tally;
use crate::task::Task;

/// A candidate with its exact score: the base pose, the grasp, the full look-up of each phase
/// scored (index 0 pick, 1 place) at its lift and `w_d · distance − w_β · mean β width`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidate {
    /// Index into the task's grasps.
    pub grasp: usize,
    pub base: BasePose,
    pub lookups: [Option<Lookup>; 2],
    /// The lift (m) of the arm base above its lowest at each phase (0 without a torso).
    pub lifts: [f64; 2],
    /// The mean β width (rad) over the phases scored.
    pub beta_width: f64,
    pub score: f64,
}

/// How a candidate's ranking key is made: `w_d · distance(from, base) − w_β · (beta_scale · β +
/// beta_offset)`, the distance term left out without `from`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RankKey {
    pub from: Option<BasePose>,
    pub beta_scale: f64,
    pub beta_offset: f64,
}

impl RankKey {
    /// The exact single-phase score from `start`.
    pub fn from_start(start: BasePose) -> RankKey {
        RankKey {
            from: Some(start),
            beta_scale: 1.0,
            beta_offset: 0.0,
        }
    }

    /// `−w_β · β`: keys completed later (the two-pose search's places, by the pick they pair
    /// with).
    pub fn beta_only() -> RankKey {
        RankKey {
            from: None,
            beta_scale: 1.0,
            beta_offset: 0.0,
        }
    }

    /// The key of `base` with β width `beta` (rad).
    #[inline]
    pub fn of(&self, w: &Weights, base: &BasePose, beta: f64) -> f64 {
        let beta = self.beta_scale * beta + self.beta_offset;
        match self.from {
            Some(f) => w.score(f.distance(base), beta),
            // The score's β term alone.
            None => 0.0 - w.beta * beta,
        }
    }
}

/// A table-feasible candidate before its exact score: its ranking key (a lower bound of the
/// score), the base pose, the grasp, and the phase it was generated for with the lift (m) that
/// puts that phase's hand on its ring.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unscored {
    pub key: f64,
    pub base: BasePose,
    pub grasp: usize,
    pub phase: Phase,
    pub lift: f64,
}

/// One approach direction φ of a fan: its unit vector, the base yaw that turns the fan's node
/// frame onto it (the arm faces the hand along φ), and the mount offset turned by that yaw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Approach {
    cos: f64,
    sin: f64,
    yaw: f64,
    mount: Vector2<f64>,
}

/// The approach directions `φ_i = γ − α_i` of one grasp and phase (fast path) for the nodes at
/// one pan, shared by the rings at its hand height: with a rotationally symmetric table the
/// ring answers (its node pan taken as 0), without it each node pan has its fan.
#[derive(Debug)]
pub(crate) struct ApproachFan {
    i_beta: u32,
    /// The node pan index (0 with symmetry).
    i_pan: u32,
    /// The hand position in the world floor plane (m).
    hand_xy: Vector2<f64>,
    /// The mount offset in the frame of the approach direction (m): a base centre stands at
    /// `g − Rz(φ) · (ρ e_x + offset)`.
    offset: Vector2<f64>,
    approaches: Vec<Approach>,
}

/// The candidates of one ring of a fan, not yet expanded, keyed by a lower bound of their keys.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RingGroup {
    pub bound: f64,
    /// Index into [`CandidatePool::fans`].
    pub fan: usize,
    pub ring: Ring,
    /// The table's answer row of the ring at the fan's pan.
    pub row: usize,
    /// The lift (m) that puts the fan's hand at the ring's height.
    pub lift: f64,
    pub phase: Phase,
    pub grasp: usize,
    pub key: RankKey,
}

/// What [`gather`] collects for the ranker.
#[derive(Debug, Default)]
pub(crate) struct CandidatePool {
    pub fans: Vec<ApproachFan>,
    pub groups: Vec<RingGroup>,
    pub unscored: Vec<Unscored>,
}

/// Table-feasible base poses of `phase` for grasp `grasp`, keyed by `key`, into `out` (see the
/// module doc). With `key.from` set, the fast path keeps each ring as a [`RingGroup`] whose bound
/// is exact for the base centres (they lie on a circle about the hand) and bounds the β term by
/// the ring's widest run at that β; without it the rings are expanded at once.
pub(crate) fn gather(
    cx: &Context<'_>,
    task: &Task<'_>,
    phase: Phase,
    grasp: usize,
    key: RankKey,
    tally: &mut Tally,
    out: &mut CandidatePool,
) {
    let index = cx.index;
    let hand = *task.hand(phase, grasp);
    let z = cx.hand_height(&hand);
    let r = hand.rotation.to_rotation_matrix().into_inner();
    let Some(sampler) = index.ring_sampler(&r) else {
        let mut bases = Vec::new();
        tally.rings(phase, generate(cx, &hand, &mut bases));
        for &(base, lift) in &bases {
            tally.generated(1);
            let look = cx.lookup(&base, lift, &hand);
            if look.feasible {
                tally.feasible(phase);
                let beta = look.beta_width(index.beta_step());
                out.unscored.push(Unscored {
                    key: key.of(&cx.opts.weights, &base, beta),
                    base,
                    grasp,
                    phase,
                    lift,
                });
            }
        }
        return;
    };
    let mut rings = cx.rings_for(z).peekable();
    tally.rings(phase, rings.peek().is_some());
    if sampler.rotation_error > cx.tol.rotation {
        return;
    }
    let da = index
        .alpha_step()
        .expect("the fast path is the paper scheme");
    let robot = cx.robot;
    let mount = robot.mount.translation.vector.xy();
    let mount_yaw = robot.mount_yaw();
    // The node pans the candidates stand at: with symmetry a ring's nodes turn onto any pan and
    // the ring answers at pan 0; without it each node of the ring answers for itself.
    let pans: Vec<(u32, f64)> = if index.by_rings() {
        vec![(0, 0.0)]
    } else {
        (0u32..).zip(index.pans()).collect()
    };
    let g = hand.translation.vector.xy();
    let fans: Vec<ApproachFan> = pans
        .iter()
        .map(|&(i_pan, theta)| {
            // The base yaw puts the node's frame (the arm base frame turned by the node's pan θ)
            // onto the approach direction: yaw = φ − θ − the mount's yaw.
            let turn = theta + mount_yaw;
            let (st, ct) = turn.sin_cos();
            // The mount offset in the frame of the approach direction: Rz(−θ − mount yaw) · mount.
            let offset = Vector2::new(ct * mount.x + st * mount.y, -st * mount.x + ct * mount.y);
            // Per approach direction φ_i = γ − α_i, once for all rings: its unit vector, the base
            // yaw and the mount offset turned by it.
            let approaches = (0..index.alpha_count())
                .map(|i| {
                    let phi = sampler.gamma - f64::from(i) * da;
                    let (sp, cp) = phi.sin_cos();
                    let (sy, cy) = (sp * ct - cp * st, cp * ct + sp * st);
                    Approach {
                        cos: cp,
                        sin: sp,
                        yaw: wrap_angle(phi - turn),
                        mount: Vector2::new(
                            cy * mount.x - sy * mount.y,
                            sy * mount.x + cy * mount.y,
                        ),
                    }
                })
                .collect();
            ApproachFan {
                i_beta: sampler.i_beta,
                i_pan,
                hand_xy: g,
                offset,
                approaches,
            }
        })
        .collect();
    let first_fan = out.fans.len();
    let mut grouped = false;
    for (ring, lift) in rings {
        let Some(pos_err) = index.on_ring(ring, z - lift) else {
            continue;
        };
        if pos_err > cx.tol.position {
            tally.generated(fans.len() * index.alpha_count() as usize);
            continue;
        }
        for (f, fan) in fans.iter().enumerate() {
            let row = index.row_of(ring, fan.i_pan);
            let beta_max = index.row_beta_max(row, sampler.i_beta);
            if beta_max == 0.0 {
                tally.generated(fan.approaches.len());
                continue;
            }
            match key.from {
                Some(from) => {
                    let radius = (Vector2::new(ring.rho, 0.0) + fan.offset).norm();
                    let d = ((from.x - g.x).powi(2) + (from.y - g.y).powi(2)).sqrt();
                    let w = &cx.opts.weights;
                    out.groups.push(RingGroup {
                        bound: w.score(
                            (d - radius).abs(),
                            key.beta_scale * beta_max + key.beta_offset,
                        ),
                        fan: first_fan + f,
                        ring: *ring,
                        row,
                        lift,
                        phase,
                        grasp,
                        key,
                    });
                    grouped = true;
                }
                None => expand_ring(
                    cx,
                    fan,
                    ring,
                    row,
                    lift,
                    phase,
                    grasp,
                    key,
                    tally,
                    &mut out.unscored,
                ),
            }
        }
    }
    if grouped {
        out.fans.extend(fans);
    }
}

/// The candidates of one ring of a fan (fast path), its answer row `row`, the arm base lifted
/// `lift` (m), into `out`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn expand_ring(
    cx: &Context<'_>,
    fan: &ApproachFan,
    ring: &Ring,
    row: usize,
    lift: f64,
    phase: Phase,
    grasp: usize,
    key: RankKey,
    tally: &mut Tally,
    out: &mut Vec<Unscored>,
) {
    let w = &cx.opts.weights;
    let g = fan.hand_xy;
    for (i_a, dir) in fan.approaches.iter().enumerate() {
        tally.generated(1);
        let Some(beta) = cx.index.row_sample(row, i_a as u32, fan.i_beta) else {
            continue;
        };
        tally.feasible(phase);
        // The arm base stands at g − ρ (cos φ, sin φ).
        let base = BasePose::new(
            g.x - ring.rho * dir.cos - dir.mount.x,
            g.y - ring.rho * dir.sin - dir.mount.y,
            dir.yaw,
        );
        out.push(Unscored {
            key: key.of(w, &base, beta),
            base,
            grasp,
            phase,
            lift,
        });
    }
}

/// The candidates of a group, expanded (see [`expand_ring`]).
pub(crate) fn expand_group(
    cx: &Context<'_>,
    fans: &[ApproachFan],
    group: &RingGroup,
    tally: &mut Tally,
) -> Vec<Unscored> {
    let mut out = Vec::new();
    expand_ring(
        cx,
        &fans[group.fan],
        &group.ring,
        group.row,
        group.lift,
        group.phase,
        group.grasp,
        group.key,
        tally,
        &mut out,
    );
    out
}

/// The candidate stage as the ranker sees it: it expands ring groups from their fans and scores
/// candidates exactly for `phases`, distance from `from`, counting in `tally`.
pub(crate) struct Scorer<'x, 'p, 's> {
    pub cx: &'x Context<'p>,
    pub task: &'x Task<'s>,
    pub fans: &'x [ApproachFan],
    pub phases: &'x [Phase],
    pub from: BasePose,
    pub tally: &'x mut Tally,
}

impl Bounded for RingGroup {
    fn bound(&self) -> f64 {
        self.bound
    }
}

impl Keyed for Unscored {
    fn key(&self) -> f64 {
        self.key
    }
}

impl Scored for Candidate {
    fn score(&self) -> f64 {
        self.score
    }
}

impl Expand<Unscored, RingGroup, Candidate> for Scorer<'_, '_, '_> {
    fn expand(&mut self, group: &RingGroup) -> Vec<Unscored> {
        expand_group(self.cx, self.fans, group, self.tally)
    }

    fn score(&mut self, item: &Unscored) -> Option<Candidate> {
        score_exactly(self.cx, self.task, item, self.phases, &self.from)
    }
}

/// Base poses that put the hand `hand` (world) on the rings near its height, at the approach
/// directions of the table's α samples, or in the uniform scheme at fixed steps (the general
/// path), each with the lift (m) that brings its ring to the hand. Returns whether any ring lies
/// near that height.
pub(crate) fn generate(
    cx: &Context<'_>,
    hand: &Isometry3<f64>,
    out: &mut Vec<(BasePose, f64)>,
) -> bool {
    let index = cx.index;
    let robot = cx.robot;
    out.clear();
    let z = cx.hand_height(hand);
    let r = hand.rotation.to_rotation_matrix().into_inner();
    let gamma = if r[(0, 0)].hypot(r[(1, 0)]) > 1e-6 {
        r[(1, 0)].atan2(r[(0, 0)])
    } else {
        r[(1, 1)].atan2(r[(0, 1)]) - std::f64::consts::FRAC_PI_2
    };
    let phis: Vec<f64> = match index.alpha_step() {
        Some(da) => {
            let n = (std::f64::consts::TAU / da - 1e-9).ceil() as usize;
            (0..n).map(|i| gamma - i as f64 * da).collect()
        }
        None => {
            let step = cx.opts.uniform_yaw_step;
            let n = (std::f64::consts::TAU / step - 1e-9).ceil() as usize;
            (0..n).map(|i| i as f64 * step).collect()
        }
    };
    let pans: Vec<f64> = match index.symmetry() {
        crate::Symmetry::FirstJointAboutZ { .. } => vec![0.0],
        crate::Symmetry::None => index.pans().collect(),
    };
    let mount_xy = Vector2::new(robot.mount.translation.x, robot.mount.translation.y);
    let mount_yaw = robot.mount_yaw();
    let g = Vector2::new(hand.translation.x, hand.translation.y);
    let mut any = false;
    for (ring, lift) in cx.rings_for(z) {
        any = true;
        for &phi in &phis {
            let a = g - Vector2::new(phi.cos(), phi.sin()) * ring.rho;
            for &theta in &pans {
                let yaw = wrap_angle(phi - theta - mount_yaw);
                let (s, c) = yaw.sin_cos();
                let m = Vector2::new(
                    c * mount_xy.x - s * mount_xy.y,
                    s * mount_xy.x + c * mount_xy.y,
                );
                out.push((BasePose::new(a.x - m.x, a.y - m.y, yaw), lift));
            }
        }
    }
    any
}

/// Whether any ring with a feasible orientation lies at the height of `hand` (world), at some
/// lift.
pub(crate) fn rings_at(cx: &Context<'_>, hand: &Isometry3<f64>) -> bool {
    cx.rings_for(cx.hand_height(hand)).next().is_some()
}

/// The exact candidate of `item` for `phases`: their full look-ups (all feasible) and the score
/// `w_d · distance − w_β · mean β width`, distance from `from`; `None` when a look-up is
/// infeasible. The phase the item was generated for is looked up at its lift; another phase (the
/// place of a common pose) at the lift that serves it best ([`Context::best_lookup`]).
pub(crate) fn score_exactly(
    cx: &Context<'_>,
    task: &Task<'_>,
    item: &Unscored,
    phases: &[Phase],
    from: &BasePose,
) -> Option<Candidate> {
    let mut lookups = [None, None];
    let mut lifts = [item.lift; 2];
    let mut beta = 0.0;
    for &phase in phases {
        let hand = task.hand(phase, item.grasp);
        let (lift, look) = if phase == item.phase {
            (item.lift, cx.lookup(&item.base, item.lift, hand))
        } else {
            cx.best_lookup(&item.base, hand)
        };
        if !look.feasible {
            return None;
        }
        beta += look.beta_width(cx.index.beta_step());
        lookups[phase.index()] = Some(look);
        lifts[phase.index()] = lift;
    }
    beta /= phases.len() as f64;
    Some(Candidate {
        grasp: item.grasp,
        base: item.base,
        lookups,
        lifts,
        beta_width: beta,
        score: cx.score(from, &item.base, beta),
    })
}

#[cfg(all(test, feature = "kinematics"))]
mod unit {
    use super::*;
    use crate::QueryOptions;
    use crate::scene::Scene;
    use crate::testing::{BLOCK_ON_TABLE, fixture, fixture_without_symmetry};

    /// The pick candidates of grasp `grasp`, keyed without a start (every ring expanded).
    fn pick_pool(
        cx: &Context<'_>,
        task: &Task<'_>,
        grasp: usize,
        tally: &mut Tally,
    ) -> CandidatePool {
        let mut pool = CandidatePool::default();
        gather(
            cx,
            task,
            Phase::Pick,
            grasp,
            RankKey::beta_only(),
            tally,
            &mut pool,
        );
        pool
    }

    /// Whether `bases` holds the base pose of `item` (and, with `same_lift`, at its lift).
    fn generated(bases: &[(BasePose, f64)], item: &Unscored, same_lift: bool) -> bool {
        bases.iter().any(|(b, lift)| {
            b.distance(&item.base) < 1e-9
                && wrap_angle(b.yaw - item.base.yaw).abs() < 1e-9
                && (!same_lift || (lift - item.lift).abs() < 1e-12)
        })
    }

    #[test]
    fn fast_path_candidates_put_the_hand_on_their_ring_at_a_table_sample() {
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut tally = Tally::new(task.grasps.len());
        let mut pool = CandidatePool::default();
        for grasp in 0..task.grasps.len() {
            gather(
                &cx,
                &task,
                Phase::Pick,
                grasp,
                RankKey::beta_only(),
                &mut tally,
                &mut pool,
            );
        }
        assert!(
            pool.groups.is_empty(),
            "without a start the rings are expanded at once"
        );
        assert!(!pool.unscored.is_empty());
        assert_eq!(tally.stats.feasible, pool.unscored.len());
        for item in &pool.unscored {
            // An independent look-up of the candidate's own hand pose finds it feasible, and the
            // hand lies at the nearest ring's radius from the arm base axis.
            let hand = task.hand(Phase::Pick, item.grasp);
            let look = planner.lookup(&item.base, item.lift, hand);
            assert!(look.feasible, "{item:?}");
            let in_arm = planner.arm_base_in_world(&item.base, item.lift).inverse() * hand;
            let rho = in_arm.translation.vector.xy().norm();
            let on_a_ring = planner
                .index
                .rings_near(in_arm.translation.z, planner.height_tol)
                .any(|r| (r.rho - rho).abs() < 1e-9);
            assert!(on_a_ring, "ρ {rho} is no ring's radius");
            // The key is the exact score's β term: a full look-up agrees.
            let exact = score_exactly(&cx, &task, item, &[Phase::Pick], &scene.start).unwrap();
            let w = planner.opts.weights;
            assert!(
                (item.key + w.distance * scene.start.distance(&item.base) - exact.score).abs()
                    < 1e-12
            );
        }
    }

    #[test]
    fn without_symmetry_the_fast_path_answers_node_by_node_as_the_general_path_does() {
        // The reference table loaded without its symmetry answers by nodes: each candidate of
        // the fast path (one fan per node pan) is a base pose of `generate` (every ring,
        // approach direction and node pan) whose full look-up is feasible with the β width of
        // its key, the hand straight above or below the node that answers.
        let f = fixture_without_symmetry();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut tally = Tally::new(task.grasps.len());
        let mut bases = Vec::new();
        let w = planner.opts.weights;
        let step = planner.index.beta_step();
        let mut found = 0;
        for grasp in 0..task.grasps.len() {
            let pool = pick_pool(&cx, &task, grasp, &mut tally);
            let hand = task.hand(Phase::Pick, grasp);
            assert!(generate(&cx, hand, &mut bases));
            for item in &pool.unscored {
                assert!(
                    generated(&bases, item, false),
                    "grasp {grasp}: {item:?} not generated"
                );
                let look = planner.lookup(&item.base, item.lift, hand);
                assert!(look.feasible, "{item:?}");
                // On the node's vertical: off it by the hand's height above the ring only.
                let in_arm = planner.arm_base_in_world(&item.base, item.lift).inverse() * hand;
                let node = planner.index.grid().node(look.node_id).unwrap();
                let dz = in_arm.translation.z - node.position[2];
                assert!(
                    (look.position_error - dz.abs()).abs() < 1e-9 && look.pan_shift == 0.0,
                    "{look:?}"
                );
                assert!((item.key + w.beta * look.beta_width(step)).abs() < 1e-12);
            }
            found += pool.unscored.len();
        }
        assert!(found > 100, "{found} candidates");
    }

    #[test]
    fn general_path_finds_the_fast_paths_candidates() {
        // `generate` (every ring and approach direction, looked up in full) holds every
        // candidate of the fast path.
        let f = fixture();
        let planner = f.planner(QueryOptions::default());
        let cx = planner.context();
        let scene = Scene::from_toml_str(BLOCK_ON_TABLE).unwrap();
        let task = Task::new(&cx, &scene);
        let mut tally = Tally::new(task.grasps.len());
        let mut bases = Vec::new();
        for grasp in [0, 7, 20] {
            let pool = pick_pool(&cx, &task, grasp, &mut tally);
            let hand = task.hand(Phase::Pick, grasp);
            assert!(generate(&cx, hand, &mut bases));
            for item in &pool.unscored {
                assert!(
                    generated(&bases, item, true),
                    "grasp {grasp}: {item:?} not generated"
                );
            }
        }
    }
}
