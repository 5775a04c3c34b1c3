//! The robot with its models (feature `kinematics`).

use std::path::{Path, PathBuf};

use graspmap_kinematics::{
    ChainSpec, Decompose, MeshOptions, Model, PackageResolver, Srdf, UrdfError, UrdfTree,
    always_in_contact,
};
use graspmap_table::{RobotFile, RobotFileRole, RobotSource};

use crate::config::{DecomposeSetting, RobotConfig, RobotDescription, UnknownSrdfLinks};
use crate::error::RobotError;
use crate::home::{HomeChoice, choose_home};
use crate::mobile::{self, MobileBase};

/// Configurations sampled to find the link pairs in contact at all of them
/// ([`Robot::auto_disabled`]).
pub const AUTO_DISABLE_SAMPLES: usize = 1000;

/// The seed of that sample.
pub const AUTO_DISABLE_SEED: u64 = 0x0067_7261_7370; // "grasp"

/// A robot: `robot.toml` (or the settings that stand for it), its URDF, and the models built from
/// them.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Where it came from.
    pub source: RobotSource,
    /// The robot directory (for a bare URDF, the URDF's directory).
    pub dir: PathBuf,
    /// The checked `robot.toml`.
    pub config: RobotConfig,
    /// The bytes of `robot.toml` (for hashing).
    pub toml_text: String,
    /// The bytes of the URDF (for hashing).
    pub urdf_text: String,
    /// The URDF file read.
    pub urdf_path: PathBuf,
    /// Where its `package://` paths are looked up: `robot.toml`'s `package_paths`, then the
    /// caller's resolver (the visual meshes of a 3D view are found this way).
    pub resolver: PackageResolver,
    /// The SRDF named by `srdf`, if any (its `path` is the file read).
    pub srdf: Option<Srdf>,
    /// The robot's other files whose bytes shape a table — every collision mesh the URDF names
    /// and the SRDF — with their digests, in canonical order (`docs/table-format.md` §6).
    pub files: Vec<RobotFile>,
    /// Without an SRDF: the link pairs (`floor` for the floor) in contact at every one of
    /// [`AUTO_DISABLE_SAMPLES`] seeded configurations, which the models do not check (parts built
    /// into each other, such as a base housing and the shoulder turning in it). A pair in contact
    /// only at some configurations, home among them, stays checked. Empty with an SRDF, whose
    /// pairs are the robot's own word.
    pub auto_disabled: Vec<(String, String)>,
    /// With an SRDF: the link pairs in contact at every one of [`AUTO_DISABLE_SAMPLES`] seeded
    /// configurations that the SRDF does not disable. While they stay checked every
    /// configuration collides, so the sweep can reach nothing: an SRDF that needs them added
    /// (`table-gen --write-srdf` writes one that has them, for review). Empty without an SRDF
    /// (such pairs are then [`Robot::auto_disabled`]).
    pub srdf_misses: Vec<(String, String)>,
    /// The links of SRDF `<disable_collisions>` pairs that the URDF does not have, the pairs left
    /// out (`collision.srdf_unknown_links = "skip"`), in file order; empty otherwise.
    pub srdf_skipped: Vec<String>,
    /// For a bare URDF given without a home: the home chosen and where it came from
    /// ([`choose_home`](crate::choose_home)); `None` when the home was given.
    pub home_choice: Option<HomeChoice>,
    /// The arm: base link to tip link with the TCP, the floor and the allowed pairs.
    pub arm: Model,
    /// The mobile base, when `[mobile]` is present.
    pub mobile: Option<MobileBase>,
}

impl Robot {
    /// Reads `dir/robot.toml` ([`RobotDescription::from_dir`]) and the URDF it names
    /// ([`Robot::from_description`]). `package://` mesh paths are looked up in the
    /// `package_paths` of `robot.toml`, then in this process's `ROS_PACKAGE_PATH` and
    /// `AMENT_PREFIX_PATH`.
    ///
    /// # Errors
    ///
    /// The errors of both.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<Robot, RobotError> {
        Robot::from_description(RobotDescription::from_dir(dir)?)
    }

    /// The arm `arm` of the robot in `dir` ([`RobotDescription::with_arm`]), as
    /// [`Robot::from_dir`] loads the top-level one.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_dir`], and [`RobotError::Field`] naming `arms` for an arm the file does
    /// not have.
    pub fn from_dir_arm(dir: impl AsRef<Path>, arm: &str) -> Result<Robot, RobotError> {
        Robot::from_description(RobotDescription::from_dir(dir)?.with_arm(arm)?)
    }

    /// [`Robot::from_dir`] with `resolver`'s search paths after those of `robot.toml`, instead of
    /// the process environment's.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_dir`].
    pub fn from_dir_with(
        dir: impl AsRef<Path>,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        Robot::from_description_with(RobotDescription::from_dir(dir)?, resolver)
    }

    /// Loads the URDF of a checked description and builds the models: the arm (the floor at
    /// `z = -floor_below_base`), and for a mobile manipulator the whole-body chain from
    /// `mobile.root_link` (the floor at `z = 0`). Checks what needs the URDF: the links, `home`
    /// against the arm's joints and limits, the allowed pairs' links, the three base joints, the
    /// mount and the floor height.
    ///
    /// # Errors
    ///
    /// [`RobotError::Io`] when the URDF cannot be read, [`RobotError::Urdf`] when it does not give
    /// the chain or a mesh is missing or unreadable, [`RobotError::Srdf`] for an unreadable SRDF,
    /// [`RobotError::Field`] naming the `robot.toml` field that disagrees with the URDF.
    pub fn from_description(description: RobotDescription) -> Result<Robot, RobotError> {
        Robot::from_description_with(description, &PackageResolver::from_env())
    }

    /// [`Robot::from_description`] with `resolver`'s search paths after those of `robot.toml`.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_description`].
    pub fn from_description_with(
        description: RobotDescription,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        let source = RobotSource::Dir {
            dir: description.dir.clone(),
        };
        Robot::load(description, resolver, source, None)
    }

    /// Loads the robot recorded as `source` (a table manifest's `robot_source`, or what a command
    /// line names): a robot directory as [`Robot::from_dir_with`] does, a bare URDF as
    /// [`Robot::from_urdf_with`] does.
    ///
    /// # Errors
    ///
    /// As those.
    pub fn from_source_with(
        source: &RobotSource,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        match source {
            RobotSource::Dir { dir } => Robot::from_dir_with(dir, resolver),
            RobotSource::Urdf { .. } => Robot::from_urdf_with(source, resolver),
        }
    }

    /// [`Robot::from_source_with`] for a table whose `robot_toml_sha256` is `toml_sha256`: of a
    /// robot directory with several arms (`[arms.NAME]`), the arm whose settings text digests to
    /// it (each arm's table digests its own, [`RobotDescription::with_arm`]), else the top-level
    /// one (the table is then stale, which its digests say).
    ///
    /// # Errors
    ///
    /// As [`Robot::from_source_with`].
    pub fn from_source_matching(
        source: &RobotSource,
        resolver: &PackageResolver,
        toml_sha256: &str,
    ) -> Result<Robot, RobotError> {
        let RobotSource::Dir { dir } = source else {
            return Robot::from_source_with(source, resolver);
        };
        let description = RobotDescription::from_dir(dir)?;
        for name in description.config.arm_names() {
            let arm = description.clone().with_arm(&name)?;
            if graspmap_table::sha256_hex(arm.toml_text.as_bytes()) == toml_sha256 {
                return Robot::from_description_with(arm, resolver);
            }
        }
        Robot::from_description_with(description, resolver)
    }

    /// A bare URDF with no `robot.toml`, from a [`RobotSource::Urdf`]: the chain from `base_link`
    /// to `tip_link`, the TCP at the tip link frame, the given home (checked against the limits
    /// like `robot.toml`'s) or else the one [`choose_home`](crate::choose_home) finds (recorded in
    /// [`Robot::home_choice`]), the floor at `z = floor_z` of the base link frame, the SRDF's pairs (if any) not
    /// checked, `package://` paths looked up in `package_paths` first. The name is the URDF's
    /// robot name (its file stem if empty). [`Robot::toml_text`] holds the settings that no file
    /// digest covers, written as a `robot.toml`, so that a table's `robot_toml_sha256` names them.
    ///
    /// # Errors
    ///
    /// As [`Robot::from_description`]; a source that is not [`RobotSource::Urdf`] is an
    /// [`RobotError::Field`] error.
    pub fn from_urdf_with(
        source: &RobotSource,
        resolver: &PackageResolver,
    ) -> Result<Robot, RobotError> {
        let RobotSource::Urdf {
            urdf,
            base_link,
            tip_link,
            srdf,
            package_paths,
            floor_z,
            home,
        } = source
        else {
            return Err(RobotError::Field {
                path: PathBuf::from("<robot source>"),
                field: "kind".into(),
                message: "not a bare URDF".into(),
            });
        };
        let urdf_err = |source| RobotError::Urdf {
            path: urdf.clone(),
            source,
        };
        if !floor_z.is_finite() {
            return Err(RobotError::Field {
                path: urdf.clone(),
                field: "floor_z".into(),
                message: format!("{floor_z} is not a finite number"),
            });
        }
        // A first load names the robot and its joints, for the name and the zero pose.
        let mut spec = ChainSpec::new(base_link.clone(), tip_link.clone());
        spec.meshes.resolver = resolver
            .clone()
            .with_package_paths(package_paths.iter().cloned());
        spec.srdf = srdf.as_ref().map(Srdf::from_file).transpose()?;
        let model = Model::from_urdf_file(urdf, &spec).map_err(urdf_err)?;
        let name = match model.name() {
            "" => urdf
                .file_stem()
                .map_or_else(|| "robot".into(), |s| s.to_string_lossy().into_owned()),
            n => n.to_owned(),
        };
        let file_name = urdf
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let settings = |home: &[f64]| {
            format!(
                "# A bare URDF: the settings that no file digest covers.\n\
                 name = {name:?}\nurdf = {file_name:?}\nbase_link = {base_link:?}\n\
                 tip_link = {tip_link:?}\nhome = {home:?}\nfloor_below_base = {below:?}\n",
                // `+ 0.0` writes a floor at 0 as `0.0`, not `-0.0`.
                below = -floor_z + 0.0,
            )
        };
        // Without a home, the robot is loaded at the zero pose first and the home chosen on its
        // own arm model, as the sweep checks it (the floor, the pairs left unchecked).
        let first_home: Vec<f64> = match home {
            Some(home) => home.clone(),
            None => model
                .joints()
                .iter()
                .map(|j| 0.0f64.clamp(j.lower, j.upper))
                .collect(),
        };
        let toml_text = settings(&first_home);
        let dir = urdf
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_owned);
        let toml_path = urdf.clone();
        let mut config = crate::RobotConfig::parse(&toml_text, &toml_path)?;
        // Paths as given, not in the hashed text: their files' digests stand for them.
        config.srdf = srdf.clone();
        config.package_paths = package_paths.clone();
        let description = RobotDescription {
            dir,
            toml_path,
            toml_text,
            config,
        };
        let mut robot = Robot::load(description, resolver, source.clone(), srdf.clone())?;
        if home.is_none() {
            let choice = choose_home(&robot.arm, robot.srdf.as_ref());
            robot.toml_text = settings(&choice.q);
            robot.config.home = choice.q.clone();
            robot.home_choice = Some(choice);
        }
        Ok(robot)
    }

    /// Builds the models of `description`. The SRDF and package paths of its config are relative
    /// to its directory, except for a bare URDF, whose paths are as given (`srdf_as_given`).
    fn load(
        description: RobotDescription,
        resolver: &PackageResolver,
        source: RobotSource,
        srdf_as_given: Option<PathBuf>,
    ) -> Result<Robot, RobotError> {
        let bare = matches!(source, RobotSource::Urdf { .. });
        let RobotDescription {
            dir,
            toml_path,
            toml_text,
            mut config,
        } = description;
        let field = |field: &str, message: String| RobotError::Field {
            path: toml_path.clone(),
            field: field.to_owned(),
            message,
        };
        let urdf_path = dir.join(&config.urdf);
        let urdf_text = std::fs::read_to_string(&urdf_path).map_err(|source| RobotError::Io {
            path: urdf_path.clone(),
            source,
        })?;
        let urdf_err = |source| RobotError::Urdf {
            path: urdf_path.clone(),
            source,
        };
        let allowed: Vec<(String, String)> = config
            .collision
            .allowed
            .iter()
            .map(|[a, b]| (a.clone(), b.clone()))
            .collect();
        let in_dir = |p: &PathBuf| if bare { p.clone() } else { dir.join(p) };
        let mut srdf = config
            .srdf
            .as_ref()
            .map(|p| Srdf::from_file(in_dir(p)))
            .transpose()?;
        let resolver = resolver
            .clone()
            .with_package_paths(config.package_paths.iter().map(in_dir));
        let view_resolver = resolver.clone();
        // The URDF is parsed once; a mobile base is worked out on its tree first, since it
        // gives the arm base height.
        let tree = UrdfTree::parse(&urdf_text).map_err(urdf_err)?;
        let mut srdf_skipped = Vec::new();
        if let (Some(srdf), UnknownSrdfLinks::Skip) =
            (srdf.as_mut(), config.collision.srdf_unknown_links)
        {
            srdf.pairs.retain(|p| {
                let known = [&p.link1, &p.link2].map(|l| tree.has_link(l));
                for (link, k) in [&p.link1, &p.link2].into_iter().zip(known) {
                    if !k && !srdf_skipped.contains(link) {
                        srdf_skipped.push(link.clone());
                    }
                }
                known.iter().all(|k| *k)
            });
        }
        let frames = match &config.mobile {
            None => None,
            Some(m) => Some(mobile::frames(
                m,
                &config,
                srdf.as_ref(),
                &tree,
                &field,
                &urdf_err,
            )?),
        };
        let floor_below_base = match (config.floor_below_base, &frames) {
            (Some(f), Some(fr)) if (f - fr.arm_height).abs() > 1e-6 => {
                return Err(field(
                    "floor_below_base",
                    format!(
                        "is {f} but the URDF puts the arm base {} m above the floor",
                        fr.arm_height
                    ),
                ));
            }
            (Some(f), _) => f,
            (None, Some(fr)) => fr.arm_height,
            (None, None) => unreachable!("checked with the file"),
        };
        config.floor_below_base = Some(floor_below_base);
        let mut spec = ChainSpec::new(config.base_link.clone(), config.tip_link.clone());
        spec.tcp = config.tcp.pose();
        spec.floor_z = Some(-floor_below_base);
        spec.allowed_pairs = allowed;
        spec.margin = config.collision.margin;
        spec.srdf = srdf.clone();
        // Joints held between the base and the arm base are the whole-body model's only.
        spec.fixed_joints = config
            .fixed_joints
            .iter()
            .filter(|(j, _)| !frames.as_ref().is_some_and(|f| f.held.contains_key(*j)))
            .map(|(j, v)| (j.clone(), *v))
            .collect();
        spec.meshes = MeshOptions {
            resolver,
            base_dir: urdf_path.parent().map(Path::to_owned),
            decompose: match &config.collision.decompose {
                DecomposeSetting::All(false) => Decompose::None,
                DecomposeSetting::All(true) => Decompose::All,
                DecomposeSetting::Links(links) => Decompose::Links(links.clone()),
            },
            ..MeshOptions::default()
        };
        let mut arm = Model::from_urdf_tree(&tree, &spec).map_err(|e| match e {
            // An SRDF of another release of the robot names links this URDF lacks.
            UrdfError::UnknownSrdfLink { .. } if !bare => field(
                "srdf",
                format!(
                    "{e}; if the SRDF is of another release of the robot, \
                     `collision.srdf_unknown_links = \"skip\"` leaves such pairs out"
                ),
            ),
            e => urdf_err(e),
        })?;
        let always = always_in_contact(&arm, AUTO_DISABLE_SAMPLES, AUTO_DISABLE_SEED);
        let (auto_disabled, srdf_misses) = if srdf.is_none() {
            (always, Vec::new())
        } else {
            (Vec::new(), always)
        };
        if !auto_disabled.is_empty() {
            arm = arm.with_allowed_pairs(&auto_disabled);
            spec.allowed_pairs.extend(auto_disabled.iter().cloned());
        }
        if config.home.len() != arm.dof() {
            return Err(field(
                "home",
                format!(
                    "has {} values but the arm has {} joints",
                    config.home.len(),
                    arm.dof()
                ),
            ));
        }
        for (j, &v) in arm.joints().iter().zip(&config.home) {
            if !(v >= j.lower && v <= j.upper) {
                return Err(field(
                    "home",
                    format!(
                        "joint `{}` = {v} is outside its limits [{}, {}]",
                        j.name, j.lower, j.upper
                    ),
                ));
            }
        }
        let mobile = match (frames, config.mobile.as_mut()) {
            (Some(frames), Some(m)) => Some(mobile::build(
                frames,
                m,
                &tree,
                &spec,
                arm.dof(),
                &field,
                &urdf_err,
            )?),
            _ => None,
        };
        let mut files = Vec::new();
        let models = std::iter::once(&arm).chain(mobile.as_ref().map(|m| &m.model));
        for mesh in models.flat_map(Model::collision_meshes) {
            if files
                .iter()
                .any(|f: &RobotFile| f.role == RobotFileRole::Mesh && f.path == mesh.uri)
            {
                continue;
            }
            let bytes = std::fs::read(&mesh.path).map_err(|source| RobotError::Io {
                path: mesh.path.clone(),
                source,
            })?;
            files.push(RobotFile::new(
                RobotFileRole::Mesh,
                mesh.uri.clone(),
                &bytes,
            ));
        }
        if let (Some(written), Some(read)) = (srdf_as_given.or(config.srdf.clone()), &srdf) {
            let bytes = std::fs::read(&read.path).map_err(|source| RobotError::Io {
                path: read.path.clone(),
                source,
            })?;
            let written = written.to_string_lossy().into_owned();
            files.push(RobotFile::new(RobotFileRole::Srdf, written, &bytes));
        }
        let files = graspmap_table::meta::canonical_robot_files(&files);
        Ok(Robot {
            source,
            dir,
            config,
            toml_text,
            urdf_text,
            urdf_path,
            resolver: view_resolver,
            srdf,
            files,
            auto_disabled,
            srdf_misses,
            srdf_skipped,
            home_choice: None,
            arm,
            mobile,
        })
    }

    /// The home configuration of the arm (rad or m, chain order).
    pub fn home(&self) -> &[f64] {
        &self.config.home
    }

    /// The distance from the arm base frame down to the floor (m): `robot.toml`'s
    /// `floor_below_base`, or for a mobile manipulator that leaves it out, the URDF's.
    pub fn floor_below_base(&self) -> f64 {
        self.config
            .floor_below_base
            .expect("filled in when the robot is loaded")
    }
}
