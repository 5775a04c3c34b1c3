#!/usr/bin/env bash
# Behaviour of two builds compared: the same inputs through each build's table-gen,
# table-validate and base-pose, then the outputs compared (Parquet files byte for byte;
# manifests, validation reports and answers as JSON with their timing keys and the table
# directory removed). For changes that must not change results (a refactoring).
#
#   tests/compare/compare-builds.sh BEFORE_BIN_DIR AFTER_BIN_DIR [WORK_DIR]
#
# Each BIN_DIR holds release (or debug) binaries table-gen, table-validate and base-pose, for
# example target/release of a worktree at the baseline commit. Exit 0 when the outputs agree,
# 1 when they differ (the differences are printed).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
before=$1 after=$2 work=${3:-$(mktemp -d)}

run() { # BIN_DIR OUT_DIR
    local bin=$1 out=$2
    rm -rf "$out" && mkdir -p "$out"
    for r in ur5 ur5-ros panda mobile-ur5; do
        "$bin/table-gen" --robot "$root/robots/$r" --out "$out/tables" --quiet --threads 2 >/dev/null
    done
    "$bin/table-gen" --robot "$root/robots/ur5" --out "$out/tables1" --quiet --threads 1 >/dev/null
    for r in ur5 panda; do
        "$bin/table-validate" "$(ls -d "$out/tables/$r"/v*/ | head -1)" --robot "$root/robots/$r" \
            --json >"$out/validate-$r.json"
    done
    for s in "$root"/docs/examples/*.toml "$root"/crates/query/benches/scenes/*.toml; do
        # A scene without a plan exits 1: its JSON is compared all the same.
        "$bin/base-pose" --table "$root/tables/reference/mobile-ur5" --robot "$root/robots/mobile-ur5" \
            --scene "$s" --json >"$out/answer-$(basename "$s" .toml).json" || [ $? -eq 1 ]
    done
}
run "$before" "$work/before"
run "$after" "$work/after"
python3 "$here/compare_outputs.py" "$work/before" "$work/after"
