//! Format versions (spec §3).
//!
//! A version is `MAJOR.MINOR`. A minor version only adds optional things (nullable columns, metadata
//! keys, manifest fields), so a reader accepts every minor version of a major it knows and refuses
//! any other major with [`VersionError::UnsupportedMajor`], which names both versions.

use std::fmt;
use std::str::FromStr;

/// A format version `MAJOR.MINOR` (spec §3), written as the string `"2.1"`.
///
/// Ordered by major, then minor.
///
/// ```
/// use graspmap_table::FormatVersion;
/// let v: FormatVersion = "2.1".parse().unwrap();
/// assert_eq!(v, FormatVersion::CURRENT);
/// assert_eq!(v.to_string(), "2.1");
/// assert!(FormatVersion::V1_0.check_readable().is_ok());
/// assert!(FormatVersion::new(3, 0).check_readable().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FormatVersion {
    /// Major version: changes that old readers would misread.
    pub major: u16,
    /// Minor version: additions of optional columns, keys and fields only.
    pub minor: u16,
}

impl FormatVersion {
    /// Version 1.0, the first version of the format.
    pub const V1_0: FormatVersion = FormatVersion { major: 1, minor: 0 };

    /// Version 2.0: the digests of the robot's other files (collision meshes, SRDF) in the
    /// metadata and the table id.
    pub const V2_0: FormatVersion = FormatVersion { major: 2, minor: 0 };

    /// Version 2.1: the strategy `self_motion` documented (spec §7.5); the files are those of 2.0.
    pub const V2_1: FormatVersion = FormatVersion { major: 2, minor: 1 };

    /// The version this crate writes and the newest it fully understands.
    pub const CURRENT: FormatVersion = FormatVersion::V2_1;

    /// The major versions this crate reads (spec §3: old tables stay readable).
    pub const READABLE_MAJORS: [u16; 2] = [1, 2];

    /// Makes a version from its parts.
    pub const fn new(major: u16, minor: u16) -> FormatVersion {
        FormatVersion { major, minor }
    }

    /// Checks that this crate can read files of this version: the major version must be one of
    /// [`FormatVersion::READABLE_MAJORS`]. Newer minor versions are readable (their extra columns
    /// are ignored, spec §10).
    ///
    /// # Errors
    ///
    /// [`VersionError::UnsupportedMajor`] naming this version and [`FormatVersion::CURRENT`].
    pub fn check_readable(self) -> Result<(), VersionError> {
        if FormatVersion::READABLE_MAJORS.contains(&self.major) {
            Ok(())
        } else {
            Err(VersionError::UnsupportedMajor {
                found: self,
                supported: FormatVersion::CURRENT,
            })
        }
    }
}

impl FormatVersion {
    /// Whether this is a later minor version of a readable major than this crate knows (spec §3:
    /// it may hold optional columns, keys and fields that a reader ignores).
    pub fn is_newer_minor(self) -> bool {
        let known_minor = match self.major {
            1 => FormatVersion::V1_0.minor,
            2 => FormatVersion::V2_1.minor,
            _ => return false,
        };
        self.minor > known_minor
    }
}

impl Default for FormatVersion {
    fn default() -> Self {
        FormatVersion::CURRENT
    }
}

impl fmt::Display for FormatVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)
    }
}

impl FromStr for FormatVersion {
    type Err = VersionError;

    /// Parses `"MAJOR.MINOR"` with decimal parts (no sign, no whitespace).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let malformed = || VersionError::Malformed {
            value: s.to_owned(),
        };
        let (major, minor) = s.split_once('.').ok_or_else(malformed)?;
        let part = |p: &str| -> Result<u16, VersionError> {
            if p.is_empty() || !p.bytes().all(|b| b.is_ascii_digit()) {
                return Err(malformed());
            }
            p.parse().map_err(|_| malformed())
        };
        Ok(FormatVersion {
            major: part(major)?,
            minor: part(minor)?,
        })
    }
}

impl serde::Serialize for FormatVersion {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for FormatVersion {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Why a format version was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum VersionError {
    /// The version string is not `MAJOR.MINOR` with decimal parts.
    #[error("malformed format version {value:?}: expected MAJOR.MINOR, e.g. \"1.0\"")]
    Malformed {
        /// The string as found.
        value: String,
    },
    /// The major version is not one this crate reads.
    #[error(
        "unsupported format version {found}: this reader writes {supported} and reads majors 1 \
         to {}; use a graspmap version that reads major {}",
        supported.major, found.major
    )]
    UnsupportedMajor {
        /// The version found in the file.
        found: FormatVersion,
        /// The version this reader supports.
        supported: FormatVersion,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_display_round_trip() {
        for (s, v) in [
            ("1.0", FormatVersion::V1_0),
            ("1.12", FormatVersion::new(1, 12)),
        ] {
            let parsed: FormatVersion = s.parse().unwrap();
            assert_eq!(parsed, v);
            assert_eq!(parsed.to_string(), s);
        }
    }

    #[test]
    fn malformed_versions_are_refused() {
        for s in [
            "", "1", "1.", ".0", "1.0.0", "v1.0", " 1.0", "1.-0", "+1.0", "1.99999",
        ] {
            assert!(
                matches!(
                    s.parse::<FormatVersion>(),
                    Err(VersionError::Malformed { .. })
                ),
                "{s:?} parsed"
            );
        }
    }

    #[test]
    fn newer_minor_is_readable_other_major_is_not() {
        assert!(FormatVersion::new(1, 7).check_readable().is_ok());
        assert!(FormatVersion::new(2, 3).check_readable().is_ok());
        let err = FormatVersion::new(3, 0).check_readable().unwrap_err();
        assert_eq!(
            err,
            VersionError::UnsupportedMajor {
                found: FormatVersion::new(3, 0),
                supported: FormatVersion::CURRENT
            }
        );
        let msg = err.to_string();
        assert!(msg.contains("3.0") && msg.contains("2.1"), "{msg}");
        assert!(FormatVersion::new(0, 9).check_readable().is_err());
    }

    #[test]
    fn ordering_is_major_then_minor() {
        assert!(FormatVersion::new(1, 9) < FormatVersion::new(2, 0));
        assert!(FormatVersion::new(1, 0) < FormatVersion::new(1, 1));
    }

    #[test]
    fn serde_uses_the_string_form() {
        let json = serde_json::to_string(&FormatVersion::V1_0).unwrap();
        assert_eq!(json, "\"1.0\"");
        let back: FormatVersion = serde_json::from_str(&json).unwrap();
        assert_eq!(back, FormatVersion::V1_0);
        assert!(serde_json::from_str::<FormatVersion>("\"one\"").is_err());
    }
}
