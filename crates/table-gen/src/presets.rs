//! Sampling presets: `robot.toml` `[presets.<name>]` first, then built-in presets scaled to the
//! arm's estimated reach, with the command line's overrides.

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use graspmap_kinematics::{Model, forward_kinematics};
use graspmap_robot::Robot;
use graspmap_table::{NodeGrid, OrientationScheme, Sampling};

use crate::GenError;

/// Explicit steps that override a preset's.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `paper` or `uniform`.
    pub scheme: Option<String>,
    /// Radius step (m).
    pub r_step: Option<f64>,
    /// Pan step (deg).
    pub pan_step_deg: Option<f64>,
    /// Tilt step (deg).
    pub tilt_step_deg: Option<f64>,
    /// α step (deg), paper scheme.
    pub alpha_step_deg: Option<f64>,
    /// β step (deg), paper scheme.
    pub beta_step_deg: Option<f64>,
    /// Orientation count, uniform scheme.
    pub count: Option<u32>,
}

/// The largest TCP distance from the base origin over 20,000 seeded
/// configurations (m): an estimate of the reach, not a bound.
pub fn estimate_reach(model: &Model) -> f64 {
    let mut data = model.new_data();
    let mut rng = SplitMix64::new(0x0072_6561_6368); // "reach"
    let mut best: f64 = 0.0;
    for _ in 0..20_000 {
        let q = random_configuration(model, &mut rng, 1.0);
        best = best.max(forward_kinematics(model, &mut data, &q).pos.norm());
    }
    best
}

/// The built-in presets for an arm of reach `reach` (m): `coarse` (about
/// 10,800 poses), `paper` (about 2,500 nodes × 648 orientations) and
/// `fine` (denser than `paper`).
pub fn builtin(name: &str, reach: f64) -> Option<Sampling> {
    let round = |v: f64| (v * 1000.0).round() / 1000.0;
    let (r_min, r_max) = (round(0.2 * reach), round(0.95 * reach));
    let (radii, pan, tilt_step, tilt_min, orient): (f64, f64, f64, f64, f64) = match name {
        "coarse" => (5.0, 60.0, 30.0, -30.0, 30.0),
        "paper" => (16.0, 30.0, 10.0, -30.0, 10.0),
        "fine" => (24.0, 20.0, 7.5, -37.5, 10.0),
        _ => return None,
    };
    let r_step = round((r_max - r_min) / (radii - 1.0));
    Some(Sampling {
        grid: NodeGrid {
            centre: [0.0; 3],
            r_min,
            r_max: round(r_min + r_step * (radii - 1.0)),
            r_step,
            pan_min_deg: 0.0,
            pan_max_deg: 360.0,
            pan_step_deg: pan,
            tilt_min_deg: tilt_min,
            tilt_max_deg: 90.0,
            tilt_step_deg: tilt_step,
        },
        orientations: OrientationScheme::Paper {
            alpha_step_deg: orient,
            beta_step_deg: orient,
        },
    })
}

/// The sampling for `preset` with `overrides` applied, validated.
pub fn resolve(robot: &Robot, preset: &str, overrides: &Overrides) -> Result<Sampling, GenError> {
    let mut sampling = match robot.config.presets.get(preset) {
        Some(sampling) => sampling.clone(),
        None => {
            builtin(preset, estimate_reach(&robot.arm)).ok_or_else(|| GenError::UnknownPreset {
                preset: preset.to_owned(),
                known: known_presets(robot),
            })?
        }
    };
    let g = &mut sampling.grid;
    if let Some(v) = overrides.r_step {
        g.r_step = v;
    }
    if let Some(v) = overrides.pan_step_deg {
        g.pan_step_deg = v;
    }
    if let Some(v) = overrides.tilt_step_deg {
        g.tilt_step_deg = v;
    }
    let (alpha0, beta0) = match sampling.orientations {
        OrientationScheme::Paper {
            alpha_step_deg,
            beta_step_deg,
        } => (alpha_step_deg, beta_step_deg),
        OrientationScheme::Uniform { .. } => (10.0, 10.0),
    };
    let scheme = overrides
        .scheme
        .clone()
        .unwrap_or_else(|| match sampling.orientations {
            OrientationScheme::Paper { .. } => "paper".into(),
            OrientationScheme::Uniform { .. } => "uniform".into(),
        });
    sampling.orientations = match scheme.as_str() {
        "paper" => OrientationScheme::Paper {
            alpha_step_deg: overrides.alpha_step_deg.unwrap_or(alpha0),
            beta_step_deg: overrides.beta_step_deg.unwrap_or(beta0),
        },
        "uniform" => OrientationScheme::Uniform {
            count: overrides.count.unwrap_or(match sampling.orientations {
                OrientationScheme::Uniform { count } => count,
                OrientationScheme::Paper { .. } => {
                    ((360.0 / alpha0).round() * (180.0 / beta0).round()) as u32
                }
            }),
        },
        other => return Err(GenError::UnknownScheme(other.to_owned())),
    };
    sampling.validate().map_err(|e| GenError::Sampling {
        preset: preset.to_owned(),
        source: e,
    })?;
    Ok(sampling)
}

fn known_presets(robot: &Robot) -> Vec<String> {
    let mut v: Vec<String> = robot.config.presets.keys().cloned().collect();
    for b in ["coarse", "paper", "fine"] {
        if !v.iter().any(|k| k == b) {
            v.push(b.to_owned());
        }
    }
    v
}
