//! Robots and sampling presets: `robot.toml` `[presets.<name>]` first, then
//! built-in presets scaled to the arm's estimated reach.

use std::path::Path;

use graspmap_kinematics::sample::{SplitMix64, random_configuration};
use std::collections::BTreeMap;

use graspmap_kinematics::{ChainSpec, Contact, Model, check_collisions, forward_kinematics};
use graspmap_robot::Robot;
use graspmap_table::{NodeGrid, OrientationScheme, Sampling};

use crate::GenError;

/// The arm a table is generated for, with the bytes that identify it.
#[derive(Clone, Debug)]
pub struct RobotSource {
    /// Robot name (table path component).
    pub name: String,
    /// Where it came from, for messages.
    pub origin: String,
    /// The URDF text (hashed into the table id).
    pub urdf_text: String,
    /// The `robot.toml` text, or for `--urdf` runs a canonical description of
    /// the command-line settings (hashed into the table id).
    pub toml_text: String,
    /// The arm model.
    pub model: Model,
    /// The home configuration.
    pub home: Vec<f64>,
    /// `[presets.*]` from `robot.toml`, each already checked.
    pub presets: BTreeMap<String, Sampling>,
    /// For `--urdf` runs: the contacts at home that were allowed.
    pub allowed_at_home: Vec<(String, String)>,
}

impl RobotSource {
    /// A robot directory (`robot.toml` + URDF).
    pub fn from_dir(dir: &Path) -> Result<Self, GenError> {
        let robot = Robot::from_dir(dir).map_err(GenError::Robot)?;
        Ok(Self {
            name: robot.config.name.clone(),
            origin: dir.display().to_string(),
            home: robot.home().to_vec(),
            presets: robot.config.presets.clone(),
            urdf_text: robot.urdf_text,
            toml_text: robot.toml_text,
            model: robot.arm,
            allowed_at_home: Vec::new(),
        })
    }

    /// A bare URDF with no `robot.toml`: home is the zero configuration
    /// (each joint clamped into its limits), the floor is the plane through
    /// the base origin, the TCP the tip link frame. Link pairs, and links and
    /// the floor, already in contact at home are allowed to touch (as a
    /// robot's own design puts them), and listed in
    /// [`RobotSource::allowed_at_home`].
    pub fn from_urdf(path: &Path, base_link: &str, tip_link: &str) -> Result<Self, GenError> {
        let urdf_text = std::fs::read_to_string(path).map_err(|source| GenError::Io {
            path: path.to_owned(),
            source,
        })?;
        let mut spec = ChainSpec::new(base_link, tip_link);
        spec.floor_z = Some(0.0);
        let model = Model::from_urdf_str(&urdf_text, &spec).map_err(|source| GenError::Urdf {
            path: path.to_owned(),
            source,
        })?;
        let home: Vec<f64> = model
            .joints()
            .iter()
            .map(|j| 0.0f64.clamp(j.lower, j.upper))
            .collect();
        let allowed = contacts_at(&model, &home);
        spec.allowed_pairs = allowed.clone();
        let model = Model::from_urdf_str(&urdf_text, &spec).map_err(|source| GenError::Urdf {
            path: path.to_owned(),
            source,
        })?;
        let name = if model.name().is_empty() {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "robot".into())
        } else {
            model.name().to_owned()
        };
        let pairs: Vec<String> = allowed
            .iter()
            .map(|(a, b)| format!("[{a:?}, {b:?}]"))
            .collect();
        let toml_text = format!(
            "# table-gen --urdf\nname = {name:?}\nbase_link = {base_link:?}\ntip_link = {tip_link:?}\nfloor_below_base = 0.0\n[collision]\nallowed = [{}]\n",
            pairs.join(", ")
        );
        Ok(Self {
            name,
            origin: path.display().to_string(),
            urdf_text,
            toml_text,
            model,
            home,
            presets: BTreeMap::new(),
            allowed_at_home: allowed,
        })
    }
}

/// Link pairs (and links with `floor`) in contact at `q`.
fn contacts_at(model: &Model, q: &[f64]) -> Vec<(String, String)> {
    let mut data = model.new_data();
    forward_kinematics(model, &mut data, q);
    let name = |shape: usize| model.links()[model.shapes()[shape].link].name.clone();
    let mut out: Vec<(String, String)> = Vec::new();
    // Disable one contact at a time until the home is free.
    let mut probe = model.clone();
    for _ in 0..model.shapes().len() * model.shapes().len() + 1 {
        let pair = match check_collisions(&probe, &data) {
            Contact::Free => break,
            Contact::Floor { shape } => (name(shape as usize), "floor".to_owned()),
            Contact::SelfCollision { a, b } => (name(a as usize), name(b as usize)),
        };
        out.push(pair);
        probe = probe.with_allowed_pairs(&out);
    }
    out
}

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
pub fn resolve(
    robot: &RobotSource,
    preset: &str,
    overrides: &Overrides,
) -> Result<Sampling, GenError> {
    let mut sampling = match robot.presets.get(preset) {
        Some(sampling) => sampling.clone(),
        None => builtin(preset, estimate_reach(&robot.model)).ok_or_else(|| {
            GenError::UnknownPreset {
                preset: preset.to_owned(),
                known: known_presets(robot),
            }
        })?,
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

fn known_presets(robot: &RobotSource) -> Vec<String> {
    let mut v: Vec<String> = robot.presets.keys().cloned().collect();
    for b in ["coarse", "paper", "fine"] {
        if !v.iter().any(|k| k == b) {
            v.push(b.to_owned());
        }
    }
    v
}
