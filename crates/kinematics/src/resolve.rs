//! Mesh paths the ROS way: `package://NAME/rest`, `file:///abs` and plain
//! paths relative to the URDF.
//!
//! A [`PackageResolver`] is built from explicit lists, so that nothing
//! depends on the process environment unless asked for with
//! [`PackageResolver::from_env`]. `package://NAME/rest` is looked up, first
//! match wins:
//!
//! 1. in each explicit package path (`--package-path`, robot.toml
//!    `package_paths`), in order: the directory is the package (its
//!    `package.xml` has `<name>NAME</name>`, or it has no `package.xml` and
//!    is called `NAME`), or it holds `NAME/`, or a `package.xml` naming
//!    `NAME` is found below it;
//! 2. in each `ROS_PACKAGE_PATH` directory (ROS 1): a `package.xml` naming
//!    `NAME` found below it, or `DIR/NAME`;
//! 3. in each `AMENT_PREFIX_PATH` prefix (ROS 2): `PREFIX/share/NAME`.
//!
//! The searches below a directory go at most [`PackageResolver::max_depth`]
//! levels down, skip hidden directories and those holding a `CATKIN_IGNORE`
//! or `COLCON_IGNORE` file, and do not look inside a package for another
//! (as `rospack` crawls). Directories are visited in name order, so the
//! result does not depend on the file system's listing order.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// A mesh path that cannot be resolved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ResolveError {
    /// No file at any of the places the path can mean.
    #[error("`{uri}` not found; looked in: {}", list(.looked))]
    NotFound {
        /// The path as written.
        uri: String,
        /// Every place looked, in order.
        looked: Vec<String>,
    },
    /// A relative path, but no directory to resolve it against (load the
    /// URDF with `Model::from_urdf_file`, or set a base directory).
    #[error("`{uri}` is relative, and no base directory is given to resolve it against")]
    NoBaseDir {
        /// The path as written.
        uri: String,
    },
    /// A URI scheme other than `package://` and `file://`, or a malformed one.
    #[error("`{uri}`: {what}")]
    BadUri {
        /// The path as written.
        uri: String,
        /// What is wrong.
        what: String,
    },
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "nowhere (no package paths are set)".into()
    } else {
        v.join("; ")
    }
}

/// Where `package://` paths are looked up (see the module doc for the
/// order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PackageResolver {
    /// Explicit package paths, searched first.
    pub package_paths: Vec<PathBuf>,
    /// ROS 1 `ROS_PACKAGE_PATH` directories.
    pub ros_package_path: Vec<PathBuf>,
    /// ROS 2 `AMENT_PREFIX_PATH` prefixes.
    pub ament_prefix_path: Vec<PathBuf>,
    /// How many directory levels the `package.xml` searches go down. Default 6.
    pub max_depth: usize,
}

impl Default for PackageResolver {
    fn default() -> Self {
        Self::new()
    }
}

impl PackageResolver {
    /// A resolver with no search paths: `package://` paths fail, `file://`
    /// and relative paths work.
    pub fn new() -> Self {
        Self {
            package_paths: Vec::new(),
            ros_package_path: Vec::new(),
            ament_prefix_path: Vec::new(),
            max_depth: 6,
        }
    }

    /// A resolver from the values of `ROS_PACKAGE_PATH` and
    /// `AMENT_PREFIX_PATH` (each a list split like `PATH`), for tests and
    /// callers that hold an environment of their own.
    pub fn from_env_values(
        ros_package_path: Option<&OsStr>,
        ament_prefix_path: Option<&OsStr>,
    ) -> Self {
        let split = |v: Option<&OsStr>| -> Vec<PathBuf> {
            v.map(|v| {
                std::env::split_paths(v)
                    .filter(|p| !p.as_os_str().is_empty())
                    .collect()
            })
            .unwrap_or_default()
        };
        Self {
            ros_package_path: split(ros_package_path),
            ament_prefix_path: split(ament_prefix_path),
            ..Self::new()
        }
    }

    /// A resolver from this process's `ROS_PACKAGE_PATH` and
    /// `AMENT_PREFIX_PATH`.
    pub fn from_env() -> Self {
        Self::from_env_values(
            std::env::var_os("ROS_PACKAGE_PATH").as_deref(),
            std::env::var_os("AMENT_PREFIX_PATH").as_deref(),
        )
    }

    /// This resolver with `dirs` searched before everything else, in order.
    pub fn with_package_paths(mut self, dirs: impl IntoIterator<Item = PathBuf>) -> Self {
        let mut v: Vec<PathBuf> = dirs.into_iter().collect();
        v.append(&mut self.package_paths);
        self.package_paths = v;
        self
    }

    /// Resolves a mesh path as written in a URDF; `base_dir` is the URDF's
    /// directory, for relative paths. The file must exist.
    ///
    /// ```
    /// use graspmap_kinematics::PackageResolver;
    /// let dir = std::env::temp_dir().join(format!("graspmap-doc-resolve-{}", std::process::id()));
    /// std::fs::create_dir_all(dir.join("my_robot/meshes")).unwrap();
    /// std::fs::write(dir.join("my_robot/meshes/base.stl"), b"").unwrap();
    /// let r = PackageResolver::new().with_package_paths([dir.clone()]);
    /// let p = r.resolve("package://my_robot/meshes/base.stl", None).unwrap();
    /// assert_eq!(p, dir.join("my_robot/meshes/base.stl"));
    /// assert!(r.resolve("package://other/x.stl", None).is_err());
    /// std::fs::remove_dir_all(&dir).unwrap();
    /// ```
    pub fn resolve(&self, uri: &str, base_dir: Option<&Path>) -> Result<PathBuf, ResolveError> {
        let bad = |what: &str| ResolveError::BadUri {
            uri: uri.to_owned(),
            what: what.to_owned(),
        };
        let not_found = |looked: Vec<String>| ResolveError::NotFound {
            uri: uri.to_owned(),
            looked,
        };
        if let Some(rest) = uri.strip_prefix("package://") {
            let (name, file) = rest
                .split_once('/')
                .ok_or_else(|| bad("a package:// path needs a package name and a file"))?;
            if name.is_empty() || file.is_empty() {
                return Err(bad("a package:// path needs a package name and a file"));
            }
            let mut looked = Vec::new();
            let Some(pkg) = self.find_package(name, &mut looked) else {
                return Err(not_found(looked));
            };
            let path = pkg.join(decode(file));
            if path.is_file() {
                return Ok(path);
            }
            looked.push(format!(
                "{} (package `{name}` found, no such file)",
                path.display()
            ));
            return Err(not_found(looked));
        }
        if let Some(rest) = uri.strip_prefix("file://") {
            let rest = rest.strip_prefix("localhost").unwrap_or(rest);
            if !rest.starts_with('/') {
                return Err(bad("a file:// path must be absolute (file:///...)"));
            }
            let path = PathBuf::from(decode(rest));
            return if path.is_file() {
                Ok(path)
            } else {
                Err(not_found(vec![path.display().to_string()]))
            };
        }
        if let Some((scheme, _)) = uri.split_once("://") {
            return Err(bad(&format!(
                "the `{scheme}://` scheme is not supported (package:// and file:// are)"
            )));
        }
        let p = Path::new(uri);
        let path = if p.is_absolute() {
            p.to_owned()
        } else {
            match base_dir {
                Some(b) => b.join(p),
                None => {
                    return Err(ResolveError::NoBaseDir {
                        uri: uri.to_owned(),
                    });
                }
            }
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(not_found(vec![path.display().to_string()]))
        }
    }

    /// The directory of package `name`, recording every place looked.
    fn find_package(&self, name: &str, looked: &mut Vec<String>) -> Option<PathBuf> {
        for dir in &self.package_paths {
            looked.push(format!("{} (package path)", dir.display()));
            match package_name(dir) {
                Some(n) if n == name => return Some(dir.clone()),
                None if dir.file_name() == Some(OsStr::new(name)) && dir.is_dir() => {
                    return Some(dir.clone());
                }
                _ => {}
            }
            let sub = dir.join(name);
            if sub.is_dir() {
                return Some(sub);
            }
            if let Some(p) = search(dir, name, self.max_depth) {
                return Some(p);
            }
        }
        for dir in &self.ros_package_path {
            looked.push(format!(
                "{} (ROS_PACKAGE_PATH, package.xml search)",
                dir.display()
            ));
            if let Some(p) = search(dir, name, self.max_depth) {
                return Some(p);
            }
            let sub = dir.join(name);
            if sub.is_dir() {
                return Some(sub);
            }
        }
        for prefix in &self.ament_prefix_path {
            let share = prefix.join("share").join(name);
            looked.push(format!("{} (AMENT_PREFIX_PATH)", share.display()));
            if share.is_dir() {
                return Some(share);
            }
        }
        None
    }
}

/// `%XX` escapes of a URI path decoded.
fn decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%'
            && i + 2 < b.len()
            && let Some(v) = std::str::from_utf8(&b[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())
        {
            out.push(v);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The `<name>` of `dir/package.xml`, if that file exists and has one.
pub(crate) fn package_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let root = graspmap_geometry::xml::parse(&text).ok()?;
    (root.name == "package")
        .then(|| root.child("name").map(|n| n.text.trim().to_owned()))
        .flatten()
}

/// A package named `name` at or below `dir`, at most `depth` levels down.
fn search(dir: &Path, name: &str, depth: usize) -> Option<PathBuf> {
    if dir.join("CATKIN_IGNORE").exists() || dir.join("COLCON_IGNORE").exists() {
        return None;
    }
    if dir.join("package.xml").is_file() {
        // A package: no package inside it.
        return (package_name(dir).as_deref() == Some(name)).then(|| dir.to_owned());
    }
    if depth == 0 {
        return None;
    }
    let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir() || t.is_symlink()))
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && !p
                    .file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with('.'))
        })
        .collect();
    subdirs.sort();
    subdirs.iter().find_map(|d| search(d, name, depth - 1))
}

#[cfg(test)]
mod tests {
    use super::decode;

    #[test]
    fn percent_escapes_decode() {
        assert_eq!(decode("a%20b/c%2Fd"), "a b/c/d");
        assert_eq!(decode("100%"), "100%");
        assert_eq!(decode("%zz"), "%zz");
    }
}
