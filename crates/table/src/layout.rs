//! Shards, file names and the table directory layout (spec §4).
//!
//! * [`Shard`] is a run's `K/N` (1-based K) and its contiguous node range.
//! * [`file_name`] and [`manifest_name`] give the canonical names: `grasps.parquet` for an
//!   unsharded run, `grasps-03-of-12.parquet` for part 3 of 12 (K zero-padded to the digits of N).
//! * [`parse_name`] recognises a name (any zero padding).
//! * [`scan_dir`] lists the parts present in a directory and refuses duplicates, mixed layouts and
//!   inconsistent shard counts; [`Listing::complete`] checks that every part is there.

use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::schema::FileKind;

/// Name of the manifest of an unsharded table, and of the merged manifest of a sharded one.
pub const MANIFEST_FILE: &str = "manifest.json";

/// A run's shard `K/N`: part `index` (K, 1-based) of `count` (N) (spec §4). `1/1` is unsharded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shard {
    /// K, in `1 ..= count`.
    pub index: u32,
    /// N, ≥ 1.
    pub count: u32,
}

impl Shard {
    /// The unsharded run, `1/1`.
    pub const UNSHARDED: Shard = Shard { index: 1, count: 1 };

    /// Shard `index/count`.
    ///
    /// # Errors
    ///
    /// [`ShardError::OutOfRange`] unless `1 ≤ index ≤ count`.
    pub fn new(index: u32, count: u32) -> Result<Shard, ShardError> {
        if index == 0 || index > count {
            Err(ShardError::OutOfRange { index, count })
        } else {
            Ok(Shard { index, count })
        }
    }

    /// Whether this is the unsharded run `1/1`.
    pub fn is_unsharded(self) -> bool {
        self.count == 1
    }

    /// The node ids of this part, `floor((K−1)·M/N) .. floor(K·M/N)` for `M = node_count`
    /// (spec §4). Concatenating the ranges of `1/N … N/N` gives `0 .. M`.
    ///
    /// ```
    /// use graspmap_table::Shard;
    /// let parts: Vec<_> = (1..=3).map(|k| Shard::new(k, 3).unwrap().node_range(10)).collect();
    /// assert_eq!(parts, vec![0..3, 3..6, 6..10]);
    /// ```
    pub fn node_range(self, node_count: u32) -> Range<u32> {
        let m = u64::from(node_count);
        // Saturating, so that a shard built with invalid public fields cannot panic here.
        let n = u64::from(self.count.max(1));
        let k = u64::from(self.index).clamp(1, n);
        let start = ((k - 1) * m / n) as u32;
        let end = (k * m / n) as u32;
        start..end
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    /// Parses `"K/N"` (decimal, no sign, no spaces), as given to `--shard` and stored in
    /// `graspmap.shard`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let malformed = || ShardError::Malformed {
            value: s.to_owned(),
        };
        let (k, n) = s.split_once('/').ok_or_else(malformed)?;
        Shard::new(
            parse_u32(k).ok_or_else(malformed)?,
            parse_u32(n).ok_or_else(malformed)?,
        )
    }
}

fn parse_u32(s: &str) -> Option<u32> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok()
}

/// Why a shard `K/N` is invalid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// Not of the form `K/N` with decimal K and N.
    #[error("malformed shard {value:?}: expected K/N, e.g. 2/8")]
    Malformed {
        /// The string as given.
        value: String,
    },
    /// K is 0 or above N.
    #[error("shard {index}/{count} is out of range: K must be in 1..={count}")]
    OutOfRange {
        /// K.
        index: u32,
        /// N.
        count: u32,
    },
}

/// A file of a table directory, by role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PartFile {
    /// One of the three Parquet files.
    Parquet(FileKind),
    /// The run's manifest (for shard `1/1`, `manifest.json`).
    Manifest,
}

impl PartFile {
    /// The four files of every part, in commit order (manifest last).
    pub const ALL: [PartFile; 4] = [
        PartFile::Parquet(FileKind::Grasps),
        PartFile::Parquet(FileKind::Nodes),
        PartFile::Parquet(FileKind::BetaRanges),
        PartFile::Manifest,
    ];

    fn stem(self) -> &'static str {
        match self {
            PartFile::Parquet(kind) => kind.stem(),
            PartFile::Manifest => "manifest",
        }
    }

    fn extension(self) -> &'static str {
        match self {
            PartFile::Parquet(_) => "parquet",
            PartFile::Manifest => "json",
        }
    }
}

impl fmt::Display for PartFile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.stem(), self.extension())
    }
}

/// The canonical name of `file` for `shard` (spec §4).
///
/// ```
/// use graspmap_table::{FileKind, PartFile, Shard, layout::file_name};
/// let grasps = PartFile::Parquet(FileKind::Grasps);
/// assert_eq!(file_name(grasps, Shard::UNSHARDED), "grasps.parquet");
/// assert_eq!(file_name(grasps, Shard::new(3, 12).unwrap()), "grasps-03-of-12.parquet");
/// assert_eq!(file_name(PartFile::Manifest, Shard::new(2, 4).unwrap()), "manifest-2-of-4.json");
/// ```
pub fn file_name(file: PartFile, shard: Shard) -> String {
    if shard.is_unsharded() {
        format!("{}.{}", file.stem(), file.extension())
    } else {
        let width = shard.count.to_string().len();
        format!(
            "{}-{:0width$}-of-{}.{}",
            file.stem(),
            shard.index,
            shard.count,
            file.extension()
        )
    }
}

/// The canonical manifest name of `shard`: `manifest.json` or `manifest-K-of-N.json`.
pub fn manifest_name(shard: Shard) -> String {
    file_name(PartFile::Manifest, shard)
}

/// What a file name means in a table directory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParsedName {
    /// A file of an unsharded table (`grasps.parquet`, ..., `manifest.json`). In a sharded
    /// directory `manifest.json` is the merged manifest.
    Unsharded(PartFile),
    /// A part file `stem-K-of-N.ext`.
    Part(PartFile, Shard),
}

/// Recognises a table file name; `None` for names that are not part of a table (including
/// hidden temporary files).
///
/// # Errors
///
/// A part name whose K is 0 or above N (`grasps-5-of-4.parquet`).
pub fn parse_name(name: &str) -> Result<Option<ParsedName>, ShardError> {
    if name.starts_with('.') {
        return Ok(None);
    }
    for file in PartFile::ALL {
        let Some(rest) = name.strip_prefix(file.stem()) else {
            continue;
        };
        let Some(middle) = rest.strip_suffix(file.extension()) else {
            continue;
        };
        if middle == "." {
            return Ok(Some(ParsedName::Unsharded(file)));
        }
        let Some(middle) = middle.strip_prefix('-').and_then(|m| m.strip_suffix('.')) else {
            continue;
        };
        let Some((k, n)) = middle.split_once("-of-") else {
            continue;
        };
        let (Some(k), Some(n)) = (parse_u32(k), parse_u32(n)) else {
            continue;
        };
        return Shard::new(k, n).map(|s| Some(ParsedName::Part(file, s)));
    }
    Ok(None)
}

/// The files of one part present in a directory.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PartFiles {
    files: BTreeMap<PartFile, PathBuf>,
}

impl PartFiles {
    /// Path of `file`, when present.
    pub fn get(&self, file: PartFile) -> Option<&Path> {
        self.files.get(&file).map(PathBuf::as_path)
    }

    /// Path of a Parquet file, when present.
    pub fn parquet(&self, kind: FileKind) -> Option<&Path> {
        self.get(PartFile::Parquet(kind))
    }

    /// The part's files that are absent.
    pub fn missing(&self) -> Vec<PartFile> {
        PartFile::ALL
            .into_iter()
            .filter(|f| !self.files.contains_key(f))
            .collect()
    }
}

/// The table files found in a directory by [`scan_dir`]: one shard count, the parts present (each
/// file at most once), and a merged manifest if any.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Listing {
    /// The directory.
    pub dir: PathBuf,
    /// N; 1 for an unsharded directory.
    pub shard_count: u32,
    /// Present parts by K.
    pub parts: BTreeMap<u32, PartFiles>,
    /// `manifest.json` of a sharded directory (for N = 1 it is part 1's manifest instead).
    pub merged_manifest: Option<PathBuf>,
}

impl Listing {
    /// Every absent file of every part `1 ..= N`, in part order.
    pub fn missing(&self) -> Vec<(Shard, PartFile)> {
        let empty = PartFiles::default();
        (1..=self.shard_count)
            .flat_map(|k| {
                let shard = Shard {
                    index: k,
                    count: self.shard_count,
                };
                self.parts
                    .get(&k)
                    .unwrap_or(&empty)
                    .missing()
                    .into_iter()
                    .map(move |f| (shard, f))
            })
            .collect()
    }

    /// Whether every file of every part is present.
    pub fn is_complete(&self) -> bool {
        self.missing().is_empty()
    }

    /// The listing, if complete (spec §4).
    ///
    /// # Errors
    ///
    /// [`LayoutError::Incomplete`] listing the absent files by name.
    pub fn complete(self) -> Result<Listing, LayoutError> {
        let missing = self.missing();
        if missing.is_empty() {
            Ok(self)
        } else {
            Err(LayoutError::Incomplete {
                dir: self.dir.clone(),
                shard_count: self.shard_count,
                missing: missing.into_iter().map(|(s, f)| file_name(f, s)).collect(),
            })
        }
    }

    /// Path of `kind` of every part, in part order (for a complete listing, one per part).
    pub fn parquet_files(&self, kind: FileKind) -> Vec<PathBuf> {
        self.parts
            .values()
            .filter_map(|p| p.parquet(kind).map(Path::to_path_buf))
            .collect()
    }

    /// The shard of part K.
    pub fn shard(&self, k: u32) -> Shard {
        Shard {
            index: k,
            count: self.shard_count,
        }
    }
}

/// Lists the table files of `dir` (spec §4). Hidden files and names that are not table files are
/// ignored. The result may be incomplete; see [`Listing::complete`].
///
/// # Errors
///
/// * [`LayoutError::Io`] when the directory cannot be read;
/// * [`LayoutError::Empty`] when it holds no table file;
/// * [`LayoutError::BadPartName`] for a part name with K outside `1 ..= N`;
/// * [`LayoutError::Duplicate`] when two names stand for one file (`grasps-1-of-4.parquet` and
///   `grasps-01-of-4.parquet`);
/// * [`LayoutError::MixedShardCounts`] for parts of different N;
/// * [`LayoutError::MixedLayouts`] for unsharded Parquet files beside part files.
pub fn scan_dir(dir: &Path) -> Result<Listing, LayoutError> {
    let io = |source| LayoutError::Io {
        dir: dir.to_path_buf(),
        source,
    };
    let mut names: Vec<String> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        if let Ok(name) = entry.file_name().into_string() {
            names.push(name);
        }
    }
    names.sort();
    let mut unsharded: BTreeMap<PartFile, PathBuf> = BTreeMap::new();
    let mut parts: BTreeMap<u32, PartFiles> = BTreeMap::new();
    let mut count: Option<(u32, String)> = None;
    for name in names {
        let parsed = parse_name(&name).map_err(|source| LayoutError::BadPartName {
            path: dir.join(&name),
            source,
        })?;
        match parsed {
            None => {}
            Some(ParsedName::Unsharded(file)) => {
                unsharded.insert(file, dir.join(&name));
            }
            Some(ParsedName::Part(file, shard)) => {
                match &count {
                    Some((n, first)) if *n != shard.count => {
                        return Err(LayoutError::MixedShardCounts {
                            dir: dir.to_path_buf(),
                            first: first.clone(),
                            second: name,
                        });
                    }
                    Some(_) => {}
                    None => count = Some((shard.count, name.clone())),
                }
                let part = parts.entry(shard.index).or_default();
                if let Some(previous) = part.files.get(&file) {
                    return Err(LayoutError::Duplicate {
                        first: previous.clone(),
                        second: dir.join(&name),
                    });
                }
                part.files.insert(file, dir.join(&name));
            }
        }
    }
    match count {
        None if unsharded.is_empty() => Err(LayoutError::Empty {
            dir: dir.to_path_buf(),
        }),
        None => Ok(Listing {
            dir: dir.to_path_buf(),
            shard_count: 1,
            parts: BTreeMap::from([(1, PartFiles { files: unsharded })]),
            merged_manifest: None,
        }),
        Some((n, first_part)) => {
            if let Some((_, path)) = unsharded.iter().find(|(f, _)| **f != PartFile::Manifest) {
                return Err(LayoutError::MixedLayouts {
                    dir: dir.to_path_buf(),
                    unsharded: path.clone(),
                    part: dir.join(first_part),
                });
            }
            Ok(Listing {
                dir: dir.to_path_buf(),
                shard_count: n,
                parts,
                merged_manifest: unsharded.remove(&PartFile::Manifest),
            })
        }
    }
}

/// Why a table directory's layout is not usable (spec §4).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LayoutError {
    /// The directory could not be listed.
    #[error("cannot list table directory {}: {source}", dir.display())]
    Io {
        /// The directory.
        dir: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// No table file in the directory.
    #[error("{} holds no table files (grasps*.parquet, nodes*.parquet, beta_ranges*.parquet, manifest*.json)", dir.display())]
    Empty {
        /// The directory.
        dir: PathBuf,
    },
    /// A part file name with K outside `1 ..= N`.
    #[error("bad part file name {}: {source}", path.display())]
    BadPartName {
        /// The file.
        path: PathBuf,
        /// What is wrong with its K/N.
        source: ShardError,
    },
    /// Two names for the same part file.
    #[error("{} and {} are the same part file; remove one", first.display(), second.display())]
    Duplicate {
        /// The first name (in name order).
        first: PathBuf,
        /// The second name.
        second: PathBuf,
    },
    /// Part files of different shard counts N.
    #[error("{} mixes shard counts: {first} and {second}", dir.display())]
    MixedShardCounts {
        /// The directory.
        dir: PathBuf,
        /// A file of the first N.
        first: String,
        /// A file of another N.
        second: String,
    },
    /// Unsharded Parquet files beside part files.
    #[error("{} mixes an unsharded table ({}) with part files ({})", dir.display(), unsharded.display(), part.display())]
    MixedLayouts {
        /// The directory.
        dir: PathBuf,
        /// An unsharded file.
        unsharded: PathBuf,
        /// A part file.
        part: PathBuf,
    },
    /// Some part files are absent.
    #[error("table in {} is incomplete ({shard_count} part(s) expected): missing {}", dir.display(), missing.join(", "))]
    Incomplete {
        /// The directory.
        dir: PathBuf,
        /// N.
        shard_count: u32,
        /// Canonical names of the absent files.
        missing: Vec<String>,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touch(dir: &Path, names: &[&str]) {
        for n in names {
            std::fs::write(dir.join(n), b"").unwrap();
        }
    }

    fn part_names(k: u32, n: u32) -> Vec<String> {
        let s = Shard::new(k, n).unwrap();
        PartFile::ALL.iter().map(|f| file_name(*f, s)).collect()
    }

    #[test]
    fn shard_parsing() {
        assert_eq!("2/8".parse::<Shard>(), Ok(Shard { index: 2, count: 8 }));
        assert_eq!("1/1".parse::<Shard>(), Ok(Shard::UNSHARDED));
        for bad in ["", "1", "1/", "/2", "a/b", "-1/2", "1/2/3", " 1/2"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(ShardError::Malformed { .. })),
                "{bad}"
            );
        }
        for bad in ["0/3", "4/3", "0/0"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(ShardError::OutOfRange { .. })),
                "{bad}"
            );
        }
        assert_eq!(Shard::new(3, 12).unwrap().to_string(), "3/12");
    }

    #[test]
    fn node_ranges_partition_the_nodes() {
        for m in [0u32, 1, 7, 100, 2380] {
            for n in [1u32, 2, 3, 8, 13] {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard::new(k, n).unwrap().node_range(m);
                    assert_eq!(r.start, next, "contiguous");
                    next = r.end;
                }
                assert_eq!(next, m, "covers all nodes");
            }
        }
        assert_eq!(Shard::new(1, 1).unwrap().node_range(u32::MAX), 0..u32::MAX);
    }

    #[test]
    fn names_round_trip_and_sort_in_part_order() {
        for n in [2u32, 9, 10, 12, 100] {
            let mut names = Vec::new();
            for k in 1..=n {
                let s = Shard::new(k, n).unwrap();
                for f in PartFile::ALL {
                    let name = file_name(f, s);
                    assert_eq!(
                        parse_name(&name),
                        Ok(Some(ParsedName::Part(f, s))),
                        "{name}"
                    );
                }
                names.push(file_name(PartFile::Parquet(FileKind::Grasps), s));
            }
            let mut sorted = names.clone();
            sorted.sort();
            assert_eq!(sorted, names, "lexical order is part order for N = {n}");
        }
        for f in PartFile::ALL {
            let name = file_name(f, Shard::UNSHARDED);
            assert_eq!(parse_name(&name), Ok(Some(ParsedName::Unsharded(f))));
        }
        assert_eq!(
            parse_name("grasps-1-of-4.parquet"),
            parse_name("grasps-01-of-4.parquet")
        );
    }

    #[test]
    fn foreign_and_temporary_names_are_ignored() {
        for name in [
            ".grasps.parquet.123-0.tmp",
            "grasps.parquet.bak",
            "grasps.csv",
            "grasps-x-of-2.parquet",
            "grasps-1-of-2.json",
            "nodes-1of2.parquet",
            "README.md",
            "graspsparquet",
        ] {
            assert_eq!(parse_name(name), Ok(None), "{name}");
        }
        assert!(parse_name("grasps-5-of-4.parquet").is_err());
    }

    #[test]
    fn complete_unsharded_and_sharded_directories() {
        let dir = tempfile::tempdir().unwrap();
        touch(
            dir.path(),
            &["grasps.parquet", "nodes.parquet", "beta_ranges.parquet"],
        );
        touch(dir.path(), &["README.md", ".nodes.parquet.1-1.tmp"]);
        let listing = scan_dir(dir.path()).unwrap();
        assert_eq!(listing.shard_count, 1);
        assert_eq!(
            listing.missing(),
            vec![(Shard::UNSHARDED, PartFile::Manifest)]
        );
        touch(dir.path(), &["manifest.json"]);
        let listing = scan_dir(dir.path()).unwrap().complete().unwrap();
        assert_eq!(
            listing.parquet_files(FileKind::Grasps),
            vec![dir.path().join("grasps.parquet")]
        );

        let dir = tempfile::tempdir().unwrap();
        for k in 1..=3 {
            let names = part_names(k, 3);
            touch(
                dir.path(),
                &names.iter().map(String::as_str).collect::<Vec<_>>(),
            );
        }
        let listing = scan_dir(dir.path()).unwrap().complete().unwrap();
        assert_eq!(listing.shard_count, 3);
        assert_eq!(listing.merged_manifest, None);
        assert_eq!(listing.parquet_files(FileKind::Nodes).len(), 3);
        touch(dir.path(), &["manifest.json"]);
        let listing = scan_dir(dir.path()).unwrap();
        assert_eq!(
            listing.merged_manifest,
            Some(dir.path().join("manifest.json"))
        );
    }

    #[test]
    fn missing_parts_are_named() {
        let dir = tempfile::tempdir().unwrap();
        for k in [1, 3] {
            let names = part_names(k, 4);
            touch(
                dir.path(),
                &names.iter().map(String::as_str).collect::<Vec<_>>(),
            );
        }
        std::fs::remove_file(dir.path().join("nodes-3-of-4.parquet")).unwrap();
        let err = scan_dir(dir.path()).unwrap().complete().unwrap_err();
        let LayoutError::Incomplete {
            missing,
            shard_count,
            ..
        } = &err
        else {
            panic!("{err}")
        };
        assert_eq!(*shard_count, 4);
        assert_eq!(
            missing,
            &[
                "grasps-2-of-4.parquet",
                "nodes-2-of-4.parquet",
                "beta_ranges-2-of-4.parquet",
                "manifest-2-of-4.json",
                "nodes-3-of-4.parquet",
                "grasps-4-of-4.parquet",
                "nodes-4-of-4.parquet",
                "beta_ranges-4-of-4.parquet",
                "manifest-4-of-4.json",
            ]
        );
        assert!(err.to_string().contains("grasps-2-of-4.parquet"));
    }

    #[test]
    fn duplicates_mixed_counts_and_mixed_layouts_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        touch(
            dir.path(),
            &["grasps-1-of-4.parquet", "grasps-01-of-4.parquet"],
        );
        assert!(matches!(
            scan_dir(dir.path()),
            Err(LayoutError::Duplicate { .. })
        ));

        let dir = tempfile::tempdir().unwrap();
        touch(
            dir.path(),
            &["grasps-1-of-4.parquet", "nodes-2-of-3.parquet"],
        );
        assert!(matches!(
            scan_dir(dir.path()),
            Err(LayoutError::MixedShardCounts { .. })
        ));

        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["grasps.parquet", "grasps-1-of-2.parquet"]);
        assert!(matches!(
            scan_dir(dir.path()),
            Err(LayoutError::MixedLayouts { .. })
        ));

        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["grasps-3-of-2.parquet"]);
        assert!(matches!(
            scan_dir(dir.path()),
            Err(LayoutError::BadPartName { .. })
        ));

        let dir = tempfile::tempdir().unwrap();
        touch(dir.path(), &["notes.txt"]);
        assert!(matches!(
            scan_dir(dir.path()),
            Err(LayoutError::Empty { .. })
        ));

        let missing = Path::new("/nonexistent/graspmap/table");
        assert!(matches!(scan_dir(missing), Err(LayoutError::Io { .. })));
    }
}
