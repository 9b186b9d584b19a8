#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""No source file of the booth is over 1,000 lines (issue 18: a longer one is split along its seams).

    python3 tests/repo/file_lengths.py ROOT      check the tree at ROOT (exit 1 naming each file over)

Reads every C++ source and header, shell script, Python and JavaScript file under the project's
code folders (config, core, device, ui, firmware, tests, systemd, .ci); data (tests/data, the fuzz
corpora) is not source.
"""
import os
import sys

LIMIT = 1000
CODE_DIRS = ["config", "core", "device", "ui", "firmware", "tests", "systemd", ".ci"]
SOURCE_ENDINGS = (".cpp", ".hpp", ".h", ".c", ".sh", ".py", ".mjs", ".js")
NOT_SOURCE = [os.path.join("tests", "data"), os.path.join("tests", "fuzz", "corpus"),
              os.path.join("tests", "fuzz", "crashes")]


def source_files(root):
    """Relative paths of the source files under the code folders, sorted."""
    found = []
    for top in CODE_DIRS:
        for folder, dirs, files in os.walk(os.path.join(root, top)):
            rel = os.path.relpath(folder, root)
            dirs[:] = [d for d in dirs if os.path.join(rel, d) not in NOT_SOURCE]
            found += [os.path.join(rel, f) for f in files if f.endswith(SOURCE_ENDINGS)]
    return sorted(found)


def line_count(path):
    with open(path, "rb") as f:
        return sum(1 for _ in f)


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = sys.argv[1]
    files = source_files(root)
    if not files:
        print(f"file_lengths: no source files under {root}", file=sys.stderr)
        return 2
    over = [(f, n) for f in files if (n := line_count(os.path.join(root, f))) > LIMIT]
    for f, n in over:
        print(f"file_lengths: {f} has {n} lines (at most {LIMIT}): split it along its seams")
    print(f"file_lengths: {len(files)} source files, {len(over)} over {LIMIT} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
