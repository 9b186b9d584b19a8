#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""SIGKILL a process at a point of its run, for the fault tests (tests/support/boothd.sh).

Usage: kill_when.py LOG CONDITION [--after-ms N] [--timeout S] -- COMMAND ARGS...

Runs COMMAND with its stdout and stderr in LOG, and SIGKILLs it at a point given by CONDITION.
The watcher starts first (a Python start-up under load can take seconds: started beside the
command, it would see the condition late).

CONDITION is one of
  log:REGEX        a line of LOG matches REGEX (Python re, searched in each line)
  files:GLOB:N     at least N paths match GLOB (e.g. a set folder filling on the stick)
The condition is polled every 2 ms (a shell loop with grep polls every 50 ms at best and misses the
short steps); when it holds, the process is killed after N ms more (default 0).

Exit: 0 killed (prints "killed at: <what matched>"), 2 the command ended before the condition,
3 timeout (the command is killed then too, so that a test never hangs).
"""
import glob
import os
import re
import subprocess
import sys
import time


def main():
    args = sys.argv[1:]
    if "--" not in args:
        sys.exit(__doc__)
    i = args.index("--")
    command = args[i + 1 :]
    args = args[:i]
    after_ms = 0.0
    timeout = 600.0
    if "--after-ms" in args:
        i = args.index("--after-ms")
        after_ms = float(args[i + 1])
        del args[i : i + 2]
    if "--timeout" in args:
        i = args.index("--timeout")
        timeout = float(args[i + 1])
        del args[i : i + 2]
    if len(args) != 2 or not command:
        sys.exit(__doc__)
    log, cond = args[0], args[1]
    kind, _, what = cond.partition(":")
    if kind == "log":
        rx = re.compile(what)
    elif kind == "files":
        pattern, _, n = what.rpartition(":")
        n = int(n)
    else:
        sys.exit("kill_when.py: unknown condition " + cond)
    out = open(log, "w")
    proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)

    def alive():
        return proc.poll() is None

    def kill():
        proc.kill()
        proc.wait()

    offset = 0
    partial = ""
    deadline = time.monotonic() + timeout
    while True:
        matched = None
        if kind == "log":
            try:
                with open(log, errors="replace") as f:
                    f.seek(offset)
                    chunk = f.read()
                    offset = f.tell()
            except FileNotFoundError:
                chunk = ""
            lines = (partial + chunk).split("\n")
            partial = lines.pop()
            for line in lines:
                if rx.search(line):
                    matched = line.strip()
                    break
        else:
            found = glob.glob(pattern)
            if len(found) >= n:
                matched = f"{len(found)} paths match {pattern}"
        if matched is not None:
            if after_ms > 0:
                time.sleep(after_ms / 1000.0)
            if not alive():
                print("ended before the kill: " + matched)
                sys.exit(2)
            kill()
            print("killed at: " + matched)
            sys.exit(0)
        if not alive():
            print("ended before: " + cond)
            sys.exit(2)
        if time.monotonic() > deadline:
            kill()
            print("timeout waiting for: " + cond)
            sys.exit(3)
        time.sleep(0.002)


if __name__ == "__main__":
    main()
