#!/usr/bin/env bash
# Every test of the project: the Rust workspace, then the Python interop tests
# (Polars, pandas, pyarrow, DuckDB, pinned in tests/requirements.txt and
# installed into a virtual environment under target/).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace

venv="$PWD/target/py-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r tests/requirements.txt
cargo build -q -p graspmap-table-gen --bin table-gen
TABLE_GEN="$PWD/target/debug/table-gen" "$venv/bin/python" -m pytest -q tests/python
