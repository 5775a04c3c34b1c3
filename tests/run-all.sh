#!/usr/bin/env bash
# Every test of the project: the Rust workspace, the query CLI, then the Python
# package, interop, analysis and README tests (Polars, pandas, pyarrow, DuckDB, matplotlib, pinned in tests/requirements.txt and
# installed into a virtual environment under target/).
set -euo pipefail
cd "$(dirname "$0")/.."

# One feature set for every cargo command here (the query crate's `cli` feature
# adds the `base-pose` binary and its tests), so that dependencies are built once.
features=(--workspace --features graspmap-query/cli)
cargo test "${features[@]}"

venv="$PWD/target/py-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r tests/requirements.txt
# The graspmap package (crates/python), built by maturin in the dev profile into target/, so
# that it reuses the dependencies `cargo test` just built (users' `pip install ./crates/python`
# builds the release profile).
py_start=$(date +%s)
VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" "$venv/bin/maturin" develop -q -m crates/python/Cargo.toml
echo "run-all.sh: the Python package built and installed in $(( $(date +%s) - py_start )) s"
# The binaries the Python tests run (test_readme.py runs the README's commands with them).
cargo build -q "${features[@]}" --bins
TABLE_GEN="$PWD/target/debug/table-gen" BASE_POSE="$PWD/target/debug/base-pose" "$venv/bin/python" -m pytest -q tests/python
