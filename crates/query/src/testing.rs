//! Fixtures of the unit tests: the committed reference table of `robots/mobile-ur5`.

use std::path::{Path, PathBuf};

use crate::{MobileRobot, Planner, QueryOptions, Symmetry, TableIndex};

/// The repository root.
pub(crate) fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The robot and the reference table, loaded once.
pub(crate) struct Fixture {
    pub robot: MobileRobot,
    pub index: TableIndex,
}

impl Fixture {
    /// A planner with `opts`.
    pub fn planner(&'static self, opts: QueryOptions) -> Planner<'static> {
        Planner::new(&self.index, &self.robot, opts).expect("planner")
    }
}

/// The directory of the one table under `tables/reference/mobile-ur5`.
pub(crate) fn reference_table() -> PathBuf {
    crate::find_table(repo().join("tables/reference/mobile-ur5")).expect("one reference table")
}

pub(crate) fn fixture() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot loads");
        let index = TableIndex::load(reference_table(), Symmetry::detect(&robot.kinematics.arm))
            .expect("reference table loads");
        Fixture { robot, index }
    })
}

/// The robot and the reference table loaded without its symmetry: answered node by node, as a
/// table whose first joint is not about the arm base z axis is.
pub(crate) fn fixture_without_symmetry() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let robot = MobileRobot::from_dir(repo().join("robots/mobile-ur5")).expect("robot loads");
        let index =
            TableIndex::load(reference_table(), Symmetry::None).expect("reference table loads");
        Fixture { robot, index }
    })
}

/// A block on a table 1.5 m ahead of the start, grasped from above, free about its vertical axis
/// every 10°.
pub(crate) const BLOCK_ON_TABLE: &str = include_str!("../tests/data/block-on-table.toml");
