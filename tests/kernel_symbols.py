#!/usr/bin/python3
"""The decoder's per-instruction-set kernels (src/polescan/decode/space_code_tile_<isa>.cc)
must define no linker-visible symbol whose name does not involve their own
namespace polescan::space_code_detail::<isa> (such names are unique to the
kernel, so no other object can share them). An inline C++ library function compiled
there for AVX2 or AVX-512 and emitted out of line would be a weak symbol the
linker may pick for every caller, and a CPU without that instruction set
would then crash in code that has nothing to do with decoding.

Usage: kernel_symbols.py NM OBJECT..."""
import re
import subprocess
import sys

nm, objects = sys.argv[1], sys.argv[2:]
problems = []
checked = 0
for path in objects:
    match = re.search(r"space_code_tile_(\w+)\.cc\.o(bj)?$", path)
    if not match:
        continue
    isa = match.group(1)
    if isa == "generic":
        continue  # the baseline: any copy of its symbols runs everywhere
    checked += 1
    listing = subprocess.run([nm, "-C", "--defined-only", path], check=True, capture_output=True, text=True).stdout
    prefix = "polescan::space_code_detail::%s::" % isa
    for line in listing.splitlines():
        parts = line.split(None, 2)
        if len(parts) != 3:
            continue
        kind, name = parts[1], parts[2]
        if kind.isupper() and prefix not in name:
            problems.append("%s: %s symbol outside %s: %s" % (path, kind, prefix, name))
for p in problems:
    print(p)
print("%d kernel objects checked, %d problems" % (checked, len(problems)))
sys.exit(1 if problems else 0)
