//! The benches' inputs: the tables, generated into `target/bench-tables/` on first use by a
//! `table-gen` run in the bench process and found there afterwards, and the scene sets.

use std::path::{Path, PathBuf};

/// The table of `robots/<robot>` at `preset`, generated once.
pub fn table(repo: &Path, robot: &str, preset: &str) -> PathBuf {
    let source = graspmap_robot::Robot::from_dir(repo.join("robots").join(robot)).expect("robot");
    let sampling =
        graspmap_table_gen::presets::resolve(&source, preset, &Default::default()).expect("preset");
    let solver = graspmap_table_gen::SolverSettings::for_model(&source.arm);
    let job = graspmap_table_gen::Job {
        robot: source,
        sampling,
        solver,
        out: repo.join("target/bench-tables"),
        threads: 0,
        shard: graspmap_table::Shard::UNSHARDED,
        resume: true,
        force: false,
        wave_nodes: 64,
        stop_after_waves: None,
    };
    let dir = job.table_dir().expect("table dir");
    if !dir.join("manifest.json").is_file() {
        eprintln!("generating {} (once)", dir.display());
        graspmap_table_gen::run(&job, &|_| {}).expect("table-gen");
    }
    dir
}

/// The scenes of one set, `single` or `two`, from the committed files of `benches/scenes/`
/// (written by `cargo run -p graspmap-query --example bench_scenes`; the Python bench plans the
/// same files).
pub fn scenes(repo: &Path, set: &str) -> Vec<graspmap_query::Scene> {
    let dir = repo.join("crates/query/benches/scenes");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("crates/query/benches/scenes")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(&format!("{set}-")) && n.ends_with(".toml"))
        })
        .collect();
    files.sort();
    assert_eq!(files.len(), 60, "{set} scenes in {}", dir.display());
    files
        .iter()
        .map(|f| graspmap_query::Scene::from_file(f).expect("scene"))
        .collect()
}
