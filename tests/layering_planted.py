#!/usr/bin/python3
"""tests/layering.py catches what it is there to catch: on a copy of the
source tree it passes, and with each planted include it fails, naming the
file: a module including another module's internal header, a tool including
one, a stage including another stage, and a lower layer including a higher
one. An internal header included by its own module passes."""
import os
import shutil
import subprocess
import sys
import tempfile

from checks import check, finish

root = sys.argv[1]
layering = os.path.join(root, "tests", "layering.py")


def run(tree):
    r = subprocess.run([sys.executable, layering, tree], capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout


def plant(tree, rel, text):
    path = os.path.join(tree, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


with tempfile.TemporaryDirectory() as work:
    clean = os.path.join(work, "clean")
    for base in ("src", "tools", "tests"):
        shutil.copytree(os.path.join(root, base), os.path.join(clean, base),
                        ignore=shutil.ignore_patterns("*.png", "*.h5", "*.ply", "fixtures"))
    plant(clean, "src/polescan/fuse/internal/planted_detail.h", "#pragma once\n")
    plant(clean, "src/polescan/fuse/planted_user.cc", '#include "polescan/fuse/internal/planted_detail.h"\n')
    code, out = run(clean)
    check(code == 0, f"the copied tree, with an internal header its own module includes, passes ({out.strip()[-200:]})")

    cases = [
        ("src/polescan/surface/planted.cc", '#include "polescan/fuse/internal/planted_detail.h"\n',
         "includes polescan/fuse/internal/planted_detail.h, internal to module fuse"),
        ("src/polescan/mesh/planted.cc", '#include "polescan/util/internal/planted.h"\n',
         "includes polescan/util/internal/planted.h, internal to module util"),
        ("tools/fuse/planted.cc", '#include "polescan/fuse/internal/planted_detail.h"\n',
         "includes polescan/fuse/internal/planted_detail.h, internal to module fuse"),
        ("src/polescan/surface/planted.cc", '#include "polescan/fuse/fuse.h"\n', "stage surface includes stage fuse"),
        ("src/polescan/mesh/planted.cc", '#include "polescan/body/body_shape.h"\n', "mesh includes body, which is not below it"),
    ]
    for index, (rel, text, expected) in enumerate(cases):
        tree = os.path.join(work, f"planted{index}")
        shutil.copytree(clean, tree)
        plant(tree, rel, text)
        code, out = run(tree)
        check(code == 1 and f"{rel}: {expected}" in out, f"{rel} planted with {text.strip()}: fails naming it")

finish()
