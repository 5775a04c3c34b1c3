#!/usr/bin/env bash
# Every test of the project: the Rust workspace, the query CLI, then the Python
# interop, analysis and README tests (Polars, pandas, pyarrow, DuckDB, matplotlib, pinned in tests/requirements.txt and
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
# The binaries the Python tests run (test_readme.py runs the README's commands with them).
cargo build -q "${features[@]}" --bins
TABLE_GEN="$PWD/target/debug/table-gen" "$venv/bin/python" -m pytest -q tests/python
