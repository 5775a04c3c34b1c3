//! Writes the query bench's scene sets to `crates/query/benches/scenes/` (60 `single-NN.toml`
//! and 60 `two-NN.toml`), the files both the Rust bench (`benches/query.rs`) and the Python one
//! (`crates/python/benches/bench_planner.py`) plan. A test checks the committed files are these.
//!
//! `cargo run -p graspmap-query --example bench_scenes`

#[path = "../tests/support/scenes.rs"]
#[allow(dead_code)]
mod scenes;

fn main() -> std::io::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes");
    std::fs::create_dir_all(&dir)?;
    for far in [false, true] {
        for (i, text) in scenes::bench_set(far).iter().enumerate() {
            let header = format!(
                "# Scene {i} of the query bench's {} set (seeded; written by `cargo run -p graspmap-query --example bench_scenes`).\n",
                if far { "\"two\"" } else { "\"single\"" }
            );
            std::fs::write(dir.join(scenes::bench_file_name(far, i)), header + text)?;
        }
    }
    println!("wrote 120 scenes to {}", dir.display());
    Ok(())
}
