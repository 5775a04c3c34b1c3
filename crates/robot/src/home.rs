//! A home for an arm whose description names none (a bare URDF given without `--home`).
//!
//! Every path of the sweep starts at home, so it must be free of the floor and of
//! self-collision, and many vendor arms touch one or the other at their zero pose (a UR5's tool
//! below its base, a Panda's link 5 on link 7). [`choose_home`] takes, in order:
//!
//! 1. the SRDF's named states (`<group_state>`: MoveIt's `ready`, `home`, `arm_up`) that name
//!    every joint of the arm, with each revolute joint's value wrapped by whole turns into its
//!    limits where it lies outside them (the Kinova Jaco 2's `arm_up` gives joint 3 −1.5707,
//!    limited to [0.33, 5.95]: a turn up, 4.7125, is in range);
//! 2. each joint's zero, clamped into its limits;
//! 3. a deterministic search about that zero pose: seeded samples in boxes of growing size about
//!    it (1/16, 1/8, 1/4, 1/2 and all of each joint's half range, [`HOME_SEARCH_SAMPLES`] each).
//!
//! A named state is the robot's own word: the free ones come first, and of them the one with the
//! best score (below; ties to the first in the file). For the zero pose and the search, being
//! free is not enough: every straight line of the sweep starts at home, and the
//! zero pose of many arms is stretched out at a singularity, with its free neighbours barely off
//! it or just above the floor. So each candidate — the zero pose if free, and the
//! [`CANDIDATES_PER_BOX`] most manipulable free samples of each box — is scored by what it is
//! for: how many of [`HOME_SCORE_TARGETS`] seeded targets (the TCP poses of free configurations,
//! so each is reachable) the plain straight line of RMRC reaches from it, without recovery, with
//! the floor and self-collision checked. The best score wins; ties go to the zero pose, then to
//! the smaller box, then to the more manipulable. "Free" is the sweep's own test of a home:
//! forward kinematics and [`check_collisions`] (the floor, and every pair the model checks).

use std::fmt;

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{
    Contact, Data, JointKind, Model, Pose, RmrcOptions, Srdf, Stop, check_collisions,
    forward_kinematics, manipulability, rmrc,
};

/// Samples per box of the search.
pub const HOME_SEARCH_SAMPLES: usize = 200;

/// The seed of the search.
pub const HOME_SEARCH_SEED: u64 = 0x686f_6d65; // "home"

/// Targets of a candidate home's score.
pub const HOME_SCORE_TARGETS: usize = 48;

/// Candidates scored per box of the search: its most manipulable free samples.
pub const CANDIDATES_PER_BOX: usize = 8;

/// The boxes of the search, as fractions of each joint's half range.
const BOXES: [f64; 5] = [1.0 / 16.0, 1.0 / 8.0, 1.0 / 4.0, 1.0 / 2.0, 1.0];

/// Where a chosen home came from.
#[derive(Clone, Debug, PartialEq)]
pub enum HomeSource {
    /// The SRDF's `<group_state>` `name` of group `group`; `wrapped` names the joints whose
    /// value was brought into their limits by whole turns.
    Named {
        /// The state's name.
        name: String,
        /// Its group.
        group: String,
        /// Joints wrapped by whole turns.
        wrapped: Vec<String>,
    },
    /// Each joint's zero, clamped into its limits.
    Zero,
    /// The search: the best-scored candidate, a free sample of the box of `fraction` of each
    /// joint's half range about the zero pose, after `tried` samples in all.
    Searched {
        /// The box, as a fraction of each joint's half range.
        fraction: f64,
        /// Samples tried.
        tried: usize,
    },
    /// Nothing free was found in `tried` samples: the zero pose, which collides.
    NotFound {
        /// Samples tried.
        tried: usize,
    },
}

/// A chosen home: the configuration, where it came from and the named states passed over.
#[derive(Clone, Debug, PartialEq)]
pub struct HomeChoice {
    /// The joint values (rad or m, chain order).
    pub q: Vec<f64>,
    /// Where they came from.
    pub source: HomeSource,
    /// Yoshikawa's manipulability of the TCP there
    /// ([`manipulability`](graspmap_kinematics::manipulability)); near 0 at a singularity, where
    /// RMRC starts with its recovery.
    pub manipulability: f64,
    /// Of the [`HOME_SCORE_TARGETS`] seeded targets, how many the plain straight line reaches
    /// from it (the score of the search; also given for a named state).
    pub straight_lines: usize,
    /// The SRDF's named states not taken, each with why (`"ready": in collision (links a and
    /// b)`), in file order.
    pub passed_over: Vec<String>,
}

impl fmt::Display for HomeSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HomeSource::Named {
                name,
                group,
                wrapped,
            } => {
                write!(f, "the SRDF's named state `{name}`")?;
                if !group.is_empty() {
                    write!(f, " (group `{group}`)")?;
                }
                if !wrapped.is_empty() {
                    write!(
                        f,
                        ", with {} wrapped by whole turns into the limits",
                        wrapped.join(", ")
                    )?;
                }
                Ok(())
            }
            HomeSource::Zero => write!(f, "each joint's zero, clamped into its limits"),
            HomeSource::Searched { fraction, tried } => write!(
                f,
                "the free configuration of the search about the zero pose whose straight lines \
                 reach the most sample targets (from the box of {fraction} of each joint's half \
                 range; {tried} samples tried)"
            ),
            HomeSource::NotFound { tried } => write!(
                f,
                "the zero pose: no free configuration in {tried} samples of the search"
            ),
        }
    }
}

/// A home for `model` (see the module doc): the best-scored free one of the SRDF's named states,
/// else the best-scored of the zero pose and the search's candidates. Deterministic: the same model
/// and SRDF give the same home. Cost: about 1,000 collision checks and, for the search, up to
/// 41 × [`HOME_SCORE_TARGETS`] straight lines of RMRC (a fraction of a second with meshes).
pub fn choose_home(model: &Model, srdf: Option<&Srdf>) -> HomeChoice {
    let mut data = model.new_data();
    let mut data_w = model.new_data();
    let mut contact_at = |q: &[f64]| -> Contact {
        forward_kinematics(model, &mut data, q);
        check_collisions(model, &data)
    };
    // The score's targets, from their own seed: the same for a named state and the search.
    let targets = score_targets(
        model,
        &mut SplitMix64::new(HOME_SEARCH_SEED ^ 0x7461_7267), // "targ"
        &mut contact_at,
    );
    let mut passed_over = Vec::new();
    let mut named = Vec::new();
    for state in srdf.map_or(&[][..], |s| &s.states[..]) {
        let mut q = Vec::with_capacity(model.dof());
        let mut wrapped = Vec::new();
        let mut why = None;
        for j in model.joints() {
            let Some(v) = state.value(&j.name) else {
                why = Some(format!("does not name joint `{}`", j.name));
                break;
            };
            match into_limits(v, j.kind, j.lower, j.upper) {
                Some(w) => {
                    if w != v {
                        wrapped.push(j.name.clone());
                    }
                    q.push(w);
                }
                None => {
                    why = Some(format!(
                        "joint `{}` = {v} is outside its limits [{}, {}]",
                        j.name, j.lower, j.upper
                    ));
                    break;
                }
            }
        }
        let why = why.or_else(|| match contact_at(&q) {
            Contact::Free => None,
            c => Some(format!("in collision ({})", describe_contact(model, c))),
        });
        match why {
            None => {
                let score = straight_lines(model, &mut data_w, &q, &targets);
                named.push((score, state, q, wrapped));
            }
            Some(why) => passed_over.push(format!("`{}`: {why}", state.name)),
        }
    }
    // The free named state whose straight lines reach the most targets; ties to the first.
    let mut best_named: Option<usize> = None;
    for (i, n) in named.iter().enumerate() {
        if best_named.is_none_or(|b| n.0 > named[b].0) {
            best_named = Some(i);
        }
    }
    if let Some(i) = best_named {
        for (k, (score, state, _, _)) in named.iter().enumerate() {
            if k != i {
                passed_over.push(format!(
                    "`{}`: free, but its straight lines reach {score} of {} sample targets",
                    state.name,
                    targets.len()
                ));
            }
        }
        let (score, state, q, wrapped) = named.swap_remove(i);
        return HomeChoice {
            manipulability: manipulability(model, &mut data_w, &q),
            straight_lines: score,
            q,
            source: HomeSource::Named {
                name: state.name.clone(),
                group: state.group.clone(),
                wrapped,
            },
            passed_over,
        };
    }
    let zero: Vec<f64> = model
        .joints()
        .iter()
        .map(|j| 0.0f64.clamp(j.lower, j.upper))
        .collect();
    // The candidates: the zero pose if free, then per box its most manipulable free samples.
    let mut candidates: Vec<(Option<f64>, f64, Vec<f64>)> = Vec::new();
    if contact_at(&zero) == Contact::Free {
        let w = manipulability(model, &mut data_w, &zero);
        candidates.push((None, w, zero.clone()));
    }
    let half: Vec<f64> = model.joints().iter().map(half_range).collect();
    let mut rng = SplitMix64::new(HOME_SEARCH_SEED);
    for fraction in BOXES {
        let mut free = Vec::new();
        for _ in 0..HOME_SEARCH_SAMPLES {
            let q: Vec<f64> = model
                .joints()
                .iter()
                .zip(&zero)
                .zip(&half)
                .map(|((j, &z), &h)| {
                    (z + fraction * h * rng.uniform(-1.0, 1.0)).clamp(j.lower, j.upper)
                })
                .collect();
            if contact_at(&q) == Contact::Free {
                free.push((Some(fraction), manipulability(model, &mut data_w, &q), q));
            }
        }
        free.sort_by(|a, b| b.1.total_cmp(&a.1));
        candidates.extend(free.into_iter().take(CANDIDATES_PER_BOX));
    }
    let tried = BOXES.len() * HOME_SEARCH_SAMPLES;
    let mut best: Option<(usize, usize)> = None;
    for (i, (_, _, q)) in candidates.iter().enumerate() {
        let score = straight_lines(model, &mut data_w, q, &targets);
        // Strictly better only: ties keep the earlier candidate (zero, smaller box, larger w).
        if best.is_none_or(|(_, s)| score > s) {
            best = Some((i, score));
        }
    }
    match best {
        Some((i, score)) => {
            let (fraction, w, q) = candidates.swap_remove(i);
            HomeChoice {
                q,
                source: match fraction {
                    None => HomeSource::Zero,
                    Some(fraction) => HomeSource::Searched { fraction, tried },
                },
                manipulability: w,
                straight_lines: score,
                passed_over,
            }
        }
        None => HomeChoice {
            manipulability: manipulability(model, &mut data_w, &zero),
            straight_lines: 0,
            q: zero,
            source: HomeSource::NotFound { tried },
            passed_over,
        },
    }
}

/// The score's targets: the TCP poses of [`HOME_SCORE_TARGETS`] seeded configurations within
/// the limits that `contact_at` finds free (at most twenty times as many drawn), so that each is
/// reachable.
fn score_targets(
    model: &Model,
    rng: &mut SplitMix64,
    contact_at: &mut impl FnMut(&[f64]) -> Contact,
) -> Vec<Pose> {
    let mut data = model.new_data();
    let mut targets = Vec::with_capacity(HOME_SCORE_TARGETS);
    for _ in 0..20 * HOME_SCORE_TARGETS {
        if targets.len() == HOME_SCORE_TARGETS {
            break;
        }
        let q = random_configuration(model, rng, 0.5);
        if contact_at(&q) == Contact::Free {
            targets.push(*forward_kinematics(model, &mut data, &q));
        }
    }
    targets
}

/// How many of `targets` the plain straight line of RMRC (no recovery; the floor and
/// self-collision checked) reaches from `home`.
fn straight_lines(model: &Model, data: &mut Data, home: &[f64], targets: &[Pose]) -> usize {
    let opts = RmrcOptions {
        recovery: false,
        ..RmrcOptions::default()
    };
    targets
        .iter()
        .filter(|t| rmrc(model, data, home, t, &opts).stop == Stop::Reached)
        .count()
}

/// Value `v` of a joint of `kind` with limits `[lower, upper]` inside them: as it is, or for a
/// rotational joint turned by whole turns; `None` when no turn brings it in.
pub fn into_limits(v: f64, kind: JointKind, lower: f64, upper: f64) -> Option<f64> {
    if (lower..=upper).contains(&v) {
        return Some(v);
    }
    if !kind.is_rotational() {
        return None;
    }
    let tau = std::f64::consts::TAU;
    let w = if v < lower {
        v + tau * ((lower - v) / tau).ceil()
    } else {
        v - tau * ((v - upper) / tau).ceil()
    };
    (lower..=upper).contains(&w).then_some(w)
}

/// Half of a joint's range, with a revolute joint's capped at π and an unlimited prismatic
/// joint's at 0.5 m.
fn half_range(j: &graspmap_kinematics::Joint) -> f64 {
    let cap = if j.kind.is_rotational() {
        std::f64::consts::PI
    } else {
        0.5
    };
    let span = 0.5 * (j.upper - j.lower);
    if span.is_finite() && span > 0.0 {
        span.min(cap)
    } else {
        cap
    }
}

/// A contact of `model` in words, by link names: ``link `a` and the floor``, ``links `a` and
/// `b` ``, or `free`. What the home choice and table-gen's home check report.
pub fn describe_contact(model: &Model, contact: Contact) -> String {
    let link = |shape: u16| {
        model.links()[model.shapes()[shape as usize].link]
            .name
            .clone()
    };
    match contact {
        Contact::Free => "free".to_owned(),
        Contact::Floor { shape } => format!("link `{}` and the floor", link(shape)),
        Contact::SelfCollision { a, b } => format!("links `{}` and `{}`", link(a), link(b)),
    }
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn values_wrap_by_whole_turns_into_the_limits() {
        use std::f64::consts::{PI, TAU};
        let r = JointKind::Revolute;
        // Inside: unchanged.
        assert_eq!(into_limits(0.3, r, -1.0, 1.0), Some(0.3));
        // One turn below the range.
        let w = into_limits(0.3 - TAU, r, -1.0, 1.0).unwrap();
        assert!((w - 0.3).abs() < 1e-12, "{w}");
        // Two turns above.
        let w = into_limits(0.3 + 2.0 * TAU, r, -1.0, 1.0).unwrap();
        assert!((w - 0.3).abs() < 1e-12, "{w}");
        // The Jaco's case: -π/2 given for a joint limited to [0.5, 5.8].
        let w = into_limits(-PI / 2.0, r, 0.5, 5.8).unwrap();
        assert!((w - 1.5 * PI).abs() < 1e-12, "{w}");
        // No turn brings it in: a gap in the range.
        assert_eq!(into_limits(2.0, r, -1.0, 1.0), None);
        // Prismatic joints do not turn.
        assert_eq!(into_limits(0.5 + TAU, JointKind::Prismatic, 0.0, 1.0), None);
    }
}
