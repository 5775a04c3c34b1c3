//! MoveIt SRDF: the link pairs never checked for collision, the named
//! states and the virtual joints.
//!
//! [`Srdf::from_file`] reads the `<disable_collisions link1= link2=
//! reason=/>` elements of an SRDF, its `<group_state>`s and its
//! `<virtual_joint>`s (groups, end effectors and the rest are ignored); give the result to
//! [`ChainSpec::srdf`](crate::ChainSpec::srdf) and every pair is skipped, as
//! MoveIt does. The loader checks that both links exist in the URDF (links
//! outside the chain are fine). [`write_srdf`] produces an SRDF holding
//! given pairs (and named states), for a user to review and commit.

use std::path::{Path, PathBuf};

use graspmap_geometry::xml;

/// One `<disable_collisions>` element.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisabledPair {
    /// `link1`.
    pub link1: String,
    /// `link2`.
    pub link2: String,
    /// `reason` (MoveIt writes `Adjacent`, `Never`, `Default`, `Always`,
    /// `User`); empty when absent.
    pub reason: String,
    /// The line of the element in its file (0 for pairs made in code).
    pub line: usize,
}

/// One `<group_state>`: a named configuration of a group's joints (MoveIt's
/// `ready`, `home`, `arm_up`, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct GroupState {
    /// `name`.
    pub name: String,
    /// `group`.
    pub group: String,
    /// Its `<joint name= value=/>` elements in file order: joint name and
    /// value (rad or m; the first number of a multi-dof joint's value).
    pub joints: Vec<(String, f64)>,
    /// The line of the element in its file.
    pub line: usize,
}

impl GroupState {
    /// The value the state gives joint `name`, if it names it.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.joints.iter().find(|(j, _)| j == name).map(|&(_, v)| v)
    }
}

/// One `<virtual_joint>`: how MoveIt attaches the URDF's root link to a
/// frame outside it (`planar` for a mobile base: x, y and a turn about z).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VirtualJoint {
    /// `name` (MoveIt names the planar joint's variables `name/x`,
    /// `name/y`, `name/theta`).
    pub name: String,
    /// `type`: `fixed`, `floating` or `planar`, as written.
    pub kind: String,
    /// `parent_frame`: the frame outside the URDF (`odom`, `world`).
    pub parent_frame: String,
    /// `child_link`: a link of the URDF, its root.
    pub child_link: String,
    /// The line of the element in its file.
    pub line: usize,
}

/// The collision rules, named states and virtual joints of an SRDF.
#[derive(Clone, Debug, PartialEq)]
pub struct Srdf {
    /// The file it was read from (named in errors).
    pub path: PathBuf,
    /// The `<robot name>`.
    pub robot: String,
    /// Its `<disable_collisions>` pairs, in file order.
    pub pairs: Vec<DisabledPair>,
    /// Its `<group_state>`s, in file order.
    pub states: Vec<GroupState>,
    /// Its `<virtual_joint>`s, in file order.
    pub virtual_joints: Vec<VirtualJoint>,
}

/// An SRDF that cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SrdfError {
    /// The file could not be read.
    #[error("cannot read SRDF `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not well-formed XML, not a `<robot>`, or a `<disable_collisions>`
    /// without both links.
    #[error("SRDF `{path}` line {line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl SrdfError {
    /// The SRDF file.
    pub fn path(&self) -> Option<&Path> {
        match self {
            SrdfError::Io { path, .. } | SrdfError::Parse { path, .. } => Some(path),
        }
    }
}

impl Srdf {
    /// Reads an SRDF file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Srdf, SrdfError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SrdfError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses SRDF text; `path` names it in errors.
    ///
    /// ```
    /// use graspmap_kinematics::Srdf;
    /// let s = Srdf::parse(r#"<robot name="r">
    ///   <disable_collisions link1="a" link2="b" reason="Adjacent"/>
    ///   <group_state name="ready" group="arm">
    ///     <joint name="j1" value="0.5"/> <joint name="j2" value="-1.2"/>
    ///   </group_state>
    ///   <virtual_joint name="base" type="planar" parent_frame="odom" child_link="a"/>
    /// </robot>"#, "r.srdf".as_ref()).unwrap();
    /// assert_eq!((s.pairs[0].link1.as_str(), s.pairs[0].link2.as_str()), ("a", "b"));
    /// assert_eq!((s.states[0].name.as_str(), s.states[0].value("j2")), ("ready", Some(-1.2)));
    /// assert_eq!(s.planar_base().map(|v| v.child_link.as_str()), Some("a"));
    /// ```
    ///
    /// # Errors
    ///
    /// [`SrdfError::Parse`] naming the line: not well-formed XML, a root other
    /// than `<robot>`, a `<disable_collisions>` without both links, a
    /// `<group_state>` without a name, a state's `<joint>` without a name
    /// or with a value that is not a finite number, or a `<virtual_joint>`
    /// without `name`, `type`, `parent_frame` or `child_link`.
    pub fn parse(text: &str, path: &Path) -> Result<Srdf, SrdfError> {
        let err = |line: usize, message: String| SrdfError::Parse {
            path: path.to_owned(),
            line,
            message,
        };
        let root = xml::parse(text).map_err(|e| err(e.line, e.message))?;
        if root.name != "robot" {
            return Err(err(
                root.line,
                format!("root element is `{}`, expected `robot`", root.name),
            ));
        }
        let mut pairs = Vec::new();
        for e in root.children_named("disable_collisions") {
            let link = |k: &str| -> Result<String, SrdfError> {
                match e.attr(k).map(str::trim) {
                    Some(v) if !v.is_empty() => Ok(v.to_owned()),
                    _ => Err(err(e.line, format!("<disable_collisions> without `{k}`"))),
                }
            };
            pairs.push(DisabledPair {
                link1: link("link1")?,
                link2: link("link2")?,
                reason: e.attr("reason").unwrap_or("").to_owned(),
                line: e.line,
            });
        }
        let mut states = Vec::new();
        for e in root.children_named("group_state") {
            let name = match e.attr("name").map(str::trim) {
                Some(v) if !v.is_empty() => v.to_owned(),
                _ => return Err(err(e.line, "<group_state> without `name`".into())),
            };
            let mut joints = Vec::new();
            for j in e.children_named("joint") {
                let joint = match j.attr("name").map(str::trim) {
                    Some(v) if !v.is_empty() => v.to_owned(),
                    _ => {
                        return Err(err(
                            j.line,
                            format!("<joint> of group state `{name}` without `name`"),
                        ));
                    }
                };
                let text = j.attr("value").unwrap_or("");
                let value = text
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        err(
                            j.line,
                            format!(
                                "joint `{joint}` of group state `{name}`: value {text:?} is not a finite number"
                            ),
                        )
                    })?;
                joints.push((joint, value));
            }
            states.push(GroupState {
                name,
                group: e.attr("group").unwrap_or("").trim().to_owned(),
                joints,
                line: e.line,
            });
        }
        let mut virtual_joints = Vec::new();
        for e in root.children_named("virtual_joint") {
            let attr = |k: &str| -> Result<String, SrdfError> {
                match e.attr(k).map(str::trim) {
                    Some(v) if !v.is_empty() => Ok(v.to_owned()),
                    _ => Err(err(e.line, format!("<virtual_joint> without `{k}`"))),
                }
            };
            virtual_joints.push(VirtualJoint {
                name: attr("name")?,
                kind: attr("type")?,
                parent_frame: attr("parent_frame")?,
                child_link: attr("child_link")?,
                line: e.line,
            });
        }
        Ok(Srdf {
            path: path.to_owned(),
            robot: root.attr("name").unwrap_or("").to_owned(),
            pairs,
            states,
            virtual_joints,
        })
    }

    /// The first `<virtual_joint type="planar">`: MoveIt's mobile base.
    pub fn planar_base(&self) -> Option<&VirtualJoint> {
        self.virtual_joints.iter().find(|v| v.kind == "planar")
    }

    /// The pairs as `(link1, link2)` names.
    pub fn link_pairs(&self) -> Vec<(String, String)> {
        self.pairs
            .iter()
            .map(|p| (p.link1.clone(), p.link2.clone()))
            .collect()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An SRDF for robot `robot` that disables `pairs` (`(link1, link2,
/// reason)`) and keeps the named `states` (say, those of the SRDF it
/// replaces), with a comment at the top saying where it came from.
///
/// ```
/// use graspmap_kinematics::{GroupState, Srdf, write_srdf};
/// let ready = GroupState {
///     name: "ready".into(),
///     group: "arm".into(),
///     joints: vec![("j1".into(), 0.5)],
///     line: 0,
/// };
/// let text = write_srdf(
///     "r",
///     &[("a".into(), "b".into(), "Always".into())],
///     std::slice::from_ref(&ready),
///     "made by a test",
/// );
/// let back = Srdf::parse(&text, "r.srdf".as_ref()).unwrap();
/// assert_eq!(back.pairs[0].reason, "Always");
/// assert_eq!(back.robot, "r");
/// assert_eq!((back.states[0].name.as_str(), back.states[0].value("j1")), ("ready", Some(0.5)));
/// ```
pub fn write_srdf(
    robot: &str,
    pairs: &[(String, String, String)],
    states: &[GroupState],
    comment: &str,
) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    if !comment.is_empty() {
        out.push_str(&format!("<!-- {} -->\n", comment.replace("--", "- -")));
    }
    out.push_str(&format!("<robot name=\"{}\">\n", escape(robot)));
    for state in states {
        out.push_str(&format!(
            "  <group_state name=\"{}\" group=\"{}\">\n",
            escape(&state.name),
            escape(&state.group)
        ));
        for (joint, value) in &state.joints {
            // `{:?}` writes the shortest text that reads back as the same f64.
            out.push_str(&format!(
                "    <joint name=\"{}\" value=\"{value:?}\"/>\n",
                escape(joint)
            ));
        }
        out.push_str("  </group_state>\n");
    }
    for (a, b, reason) in pairs {
        out.push_str(&format!(
            "  <disable_collisions link1=\"{}\" link2=\"{}\" reason=\"{}\"/>\n",
            escape(a),
            escape(b),
            escape(reason)
        ));
    }
    out.push_str("</robot>\n");
    out
}
