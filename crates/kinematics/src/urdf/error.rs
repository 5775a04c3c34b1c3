//! What the URDF loader reports: [`UrdfError`] when a file cannot become a
//! chain model, [`Warning`] for what it accepted with a remark.

use std::path::PathBuf;

use crate::mesh::MeshError;
use crate::model::MAX_DOF;
use crate::resolve::ResolveError;

/// A URDF that cannot be turned into a chain model. Every variant names the
/// element at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The XML is not a URDF urdf-rs can parse.
    #[error("cannot parse URDF: {0}")]
    Parse(String),
    /// A link named by a joint or by the caller does not exist.
    #[error("link `{link}` is not in the URDF{}", context_suffix(.context))]
    MissingLink {
        /// The missing link.
        link: String,
        /// Who named it (for example "parent of joint `j2`" or "tip link").
        context: String,
    },
    /// Two links share a name.
    #[error("link `{0}` is defined twice")]
    DuplicateLink(String),
    /// Two joints share a name.
    #[error("joint `{0}` is defined twice")]
    DuplicateJoint(String),
    /// A link is the child of two joints, or the joints form a loop.
    #[error(
        "link `{link}` has more than one parent joint (`{first}` and `{second}`): URDF must be a tree"
    )]
    Cycle {
        /// The link with two parents.
        link: String,
        /// The first parent joint.
        first: String,
        /// The second parent joint.
        second: String,
    },
    /// The tip link is not below the base link.
    #[error("no chain from base link `{base}` down to tip link `{tip}`")]
    NotConnected {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A number is NaN or infinite.
    #[error("{element}: `{field}` is {value}, expected a finite number")]
    NonFinite {
        /// The element, e.g. "joint `j2`" or "link `l3` collision 0".
        element: String,
        /// The attribute.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Mimic joints couple two joints; the chain model cannot express that.
    #[error("joint `{0}` is a mimic joint, which is not supported")]
    Mimic(String),
    /// Floating or planar joints on the chain.
    #[error(
        "joint `{joint}` has type `{kind}`, which is not supported on the chain (revolute, continuous, prismatic and fixed are)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A joint axis of zero length.
    #[error("joint `{0}` has a zero axis")]
    ZeroAxis(String),
    /// Limits with `lower >= upper` on a revolute or prismatic joint.
    #[error(
        "joint `{joint}` has limits [{lower}, {upper}]: a revolute or prismatic joint needs lower < upper (is its <limit> missing?)"
    )]
    EmptyRange {
        /// The joint.
        joint: String,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// A collision primitive with a non-positive dimension.
    #[error("link `{link}` collision {index}: {what}")]
    BadShape {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// What is wrong.
        what: String,
    },
    /// The chain has no moving joint, or more than [`MAX_DOF`].
    #[error("the chain from `{base}` to `{tip}` has {dof} moving joints; 1 to {max} are supported", max = MAX_DOF)]
    JointCount {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
        /// The number found.
        dof: usize,
    },
    /// An allowed-collision pair names a link that is not on the chain.
    #[error(
        "allowed collision pair names link `{0}`, which is not on the chain (use `floor` for the floor)"
    )]
    UnknownAllowedLink(String),
    /// A collision mesh file that cannot be found.
    #[error("link `{link}` collision {index}: mesh {source}")]
    MeshNotFound {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// The path as written, where it was looked for.
        source: Box<ResolveError>,
    },
    /// A collision mesh file that cannot be read or parsed.
    #[error("link `{link}` collision {index} (`{uri}`): {source}")]
    MeshFile {
        /// The link.
        link: String,
        /// Index of the `<collision>` element in the link.
        index: usize,
        /// The path as written in the URDF.
        uri: String,
        /// What is wrong with the file (it names the resolved path).
        source: Box<MeshError>,
    },
    /// An SRDF `<disable_collisions>` names a link the URDF does not have.
    #[error("SRDF `{path}` line {line}: link `{link}` is not in the URDF")]
    UnknownSrdfLink {
        /// The SRDF file.
        path: PathBuf,
        /// The line of the element.
        line: usize,
        /// The unknown link.
        link: String,
    },
    /// A fixed joint value names no joint off the chain, or is out of limits.
    #[error("fixed joint `{joint}`: {what}")]
    FixedJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// The decomposition names a link the URDF does not have.
    #[error("convex decomposition names link `{0}`, which is not in the URDF")]
    UnknownDecomposeLink(String),
    /// The URDF's links do not hang from one root link.
    #[error("the URDF has {}", roots_text(.0))]
    Roots(Vec<String>),
    /// A planar base ([`PlanarBase`](super::PlanarBase)) that cannot be put in front of the
    /// URDF's root link.
    #[error("planar base `{name}`: {what}")]
    PlanarBase {
        /// The planar joint's name.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// A link is not below another one.
    #[error("link `{link}` does not hang below link `{above}`")]
    NotBelow {
        /// The upper link.
        above: String,
        /// The link.
        link: String,
    },
}

fn roots_text(roots: &[String]) -> String {
    if roots.is_empty() {
        "no root link (every link is the child of a joint)".to_owned()
    } else {
        format!(
            "{} root links (links no joint has as its child): {}; it must have one",
            roots.len(),
            roots
                .iter()
                .map(|r| format!("`{r}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

fn context_suffix(c: &str) -> String {
    if c.is_empty() {
        String::new()
    } else {
        format!(" ({c})")
    }
}
