#!/usr/bin/env python3
"""Mutation check: applies deliberate source mutations one at a time to a copy of the tree,
rebuilds it incrementally and runs the tests that should notice (tests/mutation/mutants.txt).

usage: mutate.py [--quick] [--only REGEX] [--keep-going] [--jobs N] [--list]

The copy is build-mutate/src (the tracked and new files of the tree, refreshed at every run;
build-mutate/src/build is its Release build, configured once with ISOTET_WITH_TETGEN=ON and
ccache). For each mutant the file is patched (the original text must occur exactly once), the
targets the mutant's tests need are rebuilt, its ctest regex runs, and the file is restored. A
mutant is killed when the build or a test fails, survived when all pass. The table printed at the
end gives mutant, result, seconds; the exit status is 1 when a survivor is not marked
`equivalent:` in the list (or a mutant's original text is not found: the list is stale).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WORK = os.path.join(ROOT, "build-mutate")
SRC = os.path.join(WORK, "src")
BUILD = os.path.join(SRC, "build")


def parse(path):
    """Blocks of `key: value` lines separated by blank lines; `#` lines are comments. Values of
    from/to may hold \\n (newline) and \\t; keys: mutant, file, from, to, ctest, targets,
    equivalent, quick."""
    mutants, block = [], {}
    for raw in open(path, encoding="utf-8").read().split("\n") + [""]:
        if raw.startswith("#"):
            continue
        if not raw.strip():
            if block:
                mutants.append(block)
                block = {}
            continue
        key, _, value = raw.partition(":")
        value = value[1:] if value.startswith(" ") else value
        if key in ("from", "to"):
            value = value.replace("\\n", "\n").replace("\\t", "\t")
        block[key.strip()] = value
    for m in mutants:
        for key in ("mutant", "file", "from", "to", "ctest"):
            if key not in m:
                sys.exit(f"{path}: mutant {m.get('mutant', '?')}: no '{key}:' line")
    return mutants


def run(cmd, cwd, log, timeout=None):
    with open(log, "ab") as out:
        out.write(("$ " + " ".join(cmd) + "\n").encode())
        out.flush()
        try:
            return subprocess.run(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            out.write(b"timed out\n")
            return 124


def prepare(jobs, log):
    os.makedirs(SRC, exist_ok=True)
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, check=True).stdout.split(b"\0")
    # Copied only when the content differs, so an unchanged file keeps its time stamp and is not rebuilt.
    for name in (x.decode() for x in files if x and not x.startswith(b"build")):
        source, target = os.path.join(ROOT, name), os.path.join(SRC, name)
        if not os.path.isfile(source):
            continue
        if os.path.exists(target) and open(source, "rb").read() == open(target, "rb").read():
            continue
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copy2(source, target)
    if not os.path.exists(os.path.join(BUILD, "build.ninja")):
        if run(["cmake", "-S", ".", "-B", "build", "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release", "-DISOTET_WITH_TETGEN=ON",
                "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache", "-DISOTET_BUILD_BENCH=OFF"], SRC, log) != 0:
            sys.exit("mutate: configuring build-mutate/src/build failed (see build-mutate/log.txt)")
    if run(["cmake", "--build", "build", "-j", str(jobs)], SRC, log) != 0:
        sys.exit("mutate: the unmutated copy does not build (see build-mutate/log.txt)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="only the mutants marked quick: yes")
    ap.add_argument("--only", help="only mutants whose name matches this regex")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--list", action="store_true", help="check the list against the tree and print it")
    ap.add_argument("--baseline", action="store_true", help="also run every mutant's tests unmutated first")
    ap.add_argument("--mutants", default=os.path.join(ROOT, "tests", "mutation", "mutants.txt"), help="the list to use")
    args = ap.parse_args()
    mutants = parse(args.mutants)
    if args.quick:
        mutants = [m for m in mutants if m.get("quick") == "yes"]
    if args.only:
        mutants = [m for m in mutants if re.search(args.only, m["mutant"])]
    stale = []
    for m in mutants:
        text = open(os.path.join(ROOT, m["file"]), encoding="utf-8").read()
        if text.count(m["from"]) != 1:
            stale.append(f"{m['mutant']}: {m['file']} holds the original text {text.count(m['from'])} times (need 1)")
    if stale:
        print("\n".join(stale), file=sys.stderr)
        sys.exit(1)
    if args.list:
        for m in mutants:
            print(f"{m['mutant']:<34} {m['file']:<40} ctest -R '{m['ctest']}'")
        return
    os.makedirs(WORK, exist_ok=True)
    log = os.path.join(WORK, "log.txt")
    open(log, "w").close()
    print(f"mutate: {len(mutants)} mutants; preparing build-mutate/src (log: {log})", file=sys.stderr, flush=True)
    prepare(args.jobs, log)
    rows = []
    for n, m in enumerate(mutants, 1):
        path = os.path.join(SRC, m["file"])
        original = open(path, encoding="utf-8").read()
        start = time.time()
        if args.baseline:
            if run(["ctest", "--test-dir", "build", "-R", m["ctest"], "-j", str(args.jobs), "--timeout", "300"], SRC, log) != 0:
                sys.exit(f"mutate: {m['mutant']}: its tests fail without the mutation")
        try:
            with open(path, "w", encoding="utf-8") as f:
                f.write(original.replace(m["from"], m["to"], 1))
            targets = m.get("targets", "isotet_tests").split()
            built = run(["cmake", "--build", "build", "-j", str(args.jobs), "--target", *targets], SRC, log) == 0
            if not built:
                result = "killed (build)"
            else:
                listed = subprocess.run(["ctest", "--test-dir", "build", "-N", "-R", m["ctest"]], cwd=SRC,
                                        capture_output=True, text=True).stdout
                count = re.search(r"Total Tests: (\d+)", listed)
                if not count or count.group(1) == "0":
                    result = "no tests"
                else:
                    rc = run(["ctest", "--test-dir", "build", "-R", m["ctest"], "-j", str(args.jobs), "--timeout", "300",
                              "--stop-on-failure"], SRC, log)
                    result = "killed" if rc != 0 else "survived"
        finally:
            with open(path, "w", encoding="utf-8") as f:
                f.write(original)
        seconds = time.time() - start
        explained = result != "survived" or "equivalent" in m
        rows.append((m["mutant"], result + ("" if explained else " (unexplained)") + (" (equivalent)" if result == "survived" and "equivalent" in m else ""), seconds))
        print(f"[{n}/{len(mutants)}] {m['mutant']}: {rows[-1][1]} ({seconds:.0f} s)", file=sys.stderr, flush=True)
    # Rebuild the unmutated tree so the next run starts from a clean build.
    run(["cmake", "--build", "build", "-j", str(args.jobs)], SRC, log)
    print(f"{'mutant':<34} {'result':<28} seconds")
    for name, result, seconds in rows:
        print(f"{name:<34} {result:<28} {seconds:7.0f}")
    killed = sum(r[1].startswith("killed") for r in rows)
    bad = [r for r in rows if "unexplained" in r[1] or r[1] == "no tests"]
    equivalent = sum("(equivalent)" in r[1] for r in rows)
    print(f"{len(rows)} mutants: {killed} killed, {equivalent} survived as equivalent, {len(bad)} unexplained survivors"
          f" or without tests")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
