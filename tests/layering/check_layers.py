#!/usr/bin/env python3
"""The include direction of docs/architecture.md, checked over the sources.

    check_layers.py ROOT        exit 0 if every #include "..." in ROOT points down or sideways
                                where allowed, 1 (one line per offending include) otherwise
    check_layers.py --self-test exit 0 if a clean tree passes and each kind of upward include fails

Layers, lowest first: lib/core < lib/numerics < stages (lib/<stage>/, side by side, never
including one another) < lib/pipeline. formats/ uses lib/core only; the library never includes
formats/, tools/, python/, bench/ or tests/. A new folder under lib/ must be named here.
"""
import os
import re
import sys
import tempfile

CORE, NUMERICS, STAGE, PIPELINE = 0, 1, 2, 3
LIB_FOLDERS = {
    "core": CORE,
    "numerics": NUMERICS,
    "sdm": STAGE, "features": STAGE, "candidate": STAGE, "compress": STAGE, "report": STAGE,
    "labels": STAGE,
    "pipeline": PIPELINE,
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def problems(root):
    found = []
    for top in ("lib", "formats"):
        for folder, _, files in os.walk(os.path.join(root, top)):
            for name in sorted(files):
                if not name.endswith((".h", ".cpp")):
                    continue
                path = os.path.join(folder, name)
                rel = os.path.relpath(path, root).replace(os.sep, "/")
                if top == "lib" and lib_folder(rel) not in LIB_FOLDERS:
                    found.append(f"{rel}: lib/ holds only the folders of known layers")
                    continue
                with open(path, encoding="utf-8", errors="replace") as f:
                    text = f.read()
                for number, line in enumerate(text.splitlines(), 1):
                    m = INCLUDE.match(line)
                    if m:
                        why = verdict(rel, m.group(1))
                        if why:
                            found.append(f"{rel}:{number}: includes \"{m.group(1)}\": {why}")
    return found


def lib_folder(path):
    parts = path.split("/")
    return parts[1] if len(parts) >= 3 and parts[0] == "lib" else None


def verdict(source, target):
    """Why `source` may not include `target`, or None when it may."""
    if not target.startswith(("lib/", "formats/", "tools/", "python/", "bench/", "tests/")):
        return None  # a system or third-party header
    if source.startswith("formats/"):
        if target.startswith("formats/") or lib_folder(target) == "core":
            return None
        return "formats/ may use lib/core/ only"
    src_folder = lib_folder(source)
    if not target.startswith("lib/"):
        return "the library never includes formats/, tools/, python/, bench/ or tests/"
    dst_folder = lib_folder(target)
    if dst_folder not in LIB_FOLDERS:
        return f"lib/{dst_folder}/ is not a known layer"
    src, dst = LIB_FOLDERS[src_folder], LIB_FOLDERS[dst_folder]
    if dst > src:
        return f"points up (lib/{src_folder}/ is below lib/{dst_folder}/)"
    if src == STAGE and dst == STAGE and src_folder != dst_folder:
        return "stages do not include one another (the pipeline passes their results)"
    return None


def self_test():
    cases = {
        "clean": ({"lib/core/a.h": "", "lib/numerics/b.h": '#include "lib/core/a.h"',
                   "lib/sdm/c.cpp": '#include "lib/numerics/b.h"\n#include <vector>',
                   "lib/pipeline/d.cpp": '#include "lib/sdm/c.h"', "formats/e.cpp": '#include "lib/core/a.h"'}, 0),
        "core includes numerics": ({"lib/core/a.h": '#include "lib/numerics/b.h"'}, 1),
        "numerics includes a stage": ({"lib/numerics/b.cpp": '#include "lib/compress/c.h"'}, 1),
        "stage includes the pipeline": ({"lib/candidate/c.cpp": '  #  include "lib/pipeline/p.h"'}, 1),
        "stage includes a stage": ({"lib/compress/c.cpp": '#include "lib/candidate/x.h"'}, 1),
        "library includes formats": ({"lib/pipeline/p.cpp": '#include "formats/nrrd.h"'}, 1),
        "formats includes a stage": ({"formats/x.cpp": '#include "lib/report/q.h"'}, 1),
        "unknown folder": ({"lib/misc/x.cpp": ""}, 1),
        "file outside a folder": ({"lib/x.h": ""}, 1),
    }
    failed = 0
    for title, (tree, expected) in cases.items():
        with tempfile.TemporaryDirectory() as root:
            for rel, text in tree.items():
                os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
                with open(os.path.join(root, rel), "w") as f:
                    f.write(text + "\n")
            got = len(problems(root))
            if got != expected:
                print(f"self-test '{title}': {got} problems, expected {expected}")
                failed += 1
    print(f"check_layers self-test: {len(cases) - failed} of {len(cases)} cases as expected")
    return 1 if failed else 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    found = problems(sys.argv[1])
    for line in found:
        print(line)
    print(f"check_layers: {len(found)} include(s) against the layering", file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
