"""Compares the outputs of compare-builds.sh: Parquet files byte for byte, JSON with its
timing keys and table directories left out. Prints each difference; exit 1 if any."""

import hashlib
import json
import pathlib
import re
import sys

IGNORED = re.compile(r"elapsed|wall_time")


def strip(value):
    if isinstance(value, dict):
        return {
            k: strip(v)
            for k, v in value.items()
            if not IGNORED.search(k) and k != "dir"
        }
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


def main(before: pathlib.Path, after: pathlib.Path) -> int:
    differences = 0
    files = sorted(p.relative_to(before) for p in before.rglob("*") if p.is_file())
    for rel in files:
        a, b = before / rel, after / rel
        if not b.is_file():
            print(f"missing after: {rel}")
            differences += 1
        elif rel.suffix == ".json":
            if strip(json.loads(a.read_text())) != strip(json.loads(b.read_text())):
                print(f"differs: {rel}")
                differences += 1
        elif hashlib.sha256(a.read_bytes()).digest() != hashlib.sha256(b.read_bytes()).digest():
            print(f"differs: {rel}")
            differences += 1
    print(f"{len(files)} files compared, {differences} differ")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])))
