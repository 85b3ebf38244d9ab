#!/usr/bin/env python3
"""Doctest titles that ctest can run, checked over the test sources.

    check_test_titles.py ROOT        exit 0 if no TEST_CASE title under ROOT/tests holds a
                                     character that doctest_discover_tests cuts a name at, 1 (one
                                     line per title) otherwise
    check_test_titles.py --self-test exit 0 if a clean file passes and each bad title fails

Why: doctest_discover_tests (doctestAddTests.cmake) reads the list of titles as a CMake list,
which splits at ';'; each piece became a ctest entry that matched no test case and passed (found
at 7eb60d5: 12 titles, two mutants survived behind them). An unbalanced '[' or ']' changes how
the same list splits (CMake keeps a bracketed run as one element), so titles hold neither.
"""
import os
import re
import sys
import tempfile

TITLE = re.compile(r'\bTEST_CASE(?:_TEMPLATE)?\s*\(\s*"((?:[^"\\]|\\.)*)"')
BAD = set(';[]')


def problems(root):
    found = []
    for folder, _, files in os.walk(os.path.join(root, "tests")):
        for name in sorted(files):
            if not name.endswith((".cpp", ".h")):
                continue
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
            for match in TITLE.finditer(text):
                bad = sorted(set(match.group(1)) & BAD)
                if bad:
                    line = text.count("\n", 0, match.start()) + 1
                    found.append(f"{os.path.relpath(path, root)}:{line}: TEST_CASE title holds "
                                 f"{' '.join(repr(c) for c in bad)}, which ctest's discovery cuts at: "
                                 f"\"{match.group(1)}\"")
    return found


def self_test():
    cases = {
        'TEST_CASE("clean: a title, with commas (and parentheses)") {}': 0,
        'TEST_CASE("cut: a; b") {}': 1,
        'TEST_CASE(\n  "cut on the next line: x; y") {}': 1,
        'TEST_CASE("bracket [slow]") {}': 1,
        'TEST_CASE_TEMPLATE("template; cut", T, int) {}': 1,
        'SUBCASE("a subcase; may hold it") {}': 0,
    }
    failures = 0
    for source, expected in cases.items():
        with tempfile.TemporaryDirectory() as root:
            os.makedirs(os.path.join(root, "tests"))
            with open(os.path.join(root, "tests", "a_test.cpp"), "w") as f:
                f.write(source + "\n")
            got = len(problems(root))
            if got != expected:
                print(f"self-test: {source!r}: {got} problem(s), expected {expected}")
                failures += 1
    print(f"self-test: {len(cases) - failures} of {len(cases)} cases as expected")
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    found = problems(argv[1])
    for line in found:
        print(line)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
