#!/usr/bin/python3
"""The project's layering rules, checked on the source tree:
- HDF5 is called only in src/polescan/bundle;
- CLI parsing (CLI11) happens only in tools/;
- a module includes only modules of lower layers (or earlier ones of its own
  data/shared layer); stage modules never include one another;
- a module's internal headers (src/polescan/M/internal/) are included only
  by M's own files: not by another module, a tool or a test outside M
  (bench/ may, since the benchmarks time internals on purpose);
- CGAL appears only in src/polescan/surface (licence boundary)."""
import os
import re
import sys

root = sys.argv[1]
LAYERS = [
    ["util", "geometry"],            # base (in order)
    ["rig", "bundle", "range", "mesh"],  # data (in order)
    ["measure", "body"],             # shared (in order)
    ["simulate", "import", "decode", "calib", "fuse", "surface", "fit", "report", "farm"],  # stages (side by side)
]
rank = {}
for layer_index, layer in enumerate(LAYERS):
    for position, module in enumerate(layer):
        rank[module] = (layer_index, position)
STAGES = set(LAYERS[-1])

hdf5_pattern = re.compile(r'#\s*include\s*[<"](hdf5\.h|H5Cpp\.h|H5[A-Za-z]*\.h)[>"]|\bH5[A-Z][a-z]*[a-z_0-9]*\s*\(')
cli_pattern = re.compile(r'#\s*include\s*[<"]CLI/')
cgal_pattern = re.compile(r'#\s*include\s*[<"]CGAL/')
include_pattern = re.compile(r'#\s*include\s*"polescan/([a-z_]+)/')
internal_pattern = re.compile(r'#\s*include\s*"(polescan/([a-z_]+)/internal/[^"]+)"')
problems = []
for base in ("src", "tools", "tests"):
    for folder, _, files in os.walk(os.path.join(root, base)):
        for name in files:
            if not name.endswith((".cc", ".h", ".inl")):
                continue
            path = os.path.join(folder, name)
            rel = os.path.relpath(path, root)
            text = open(path, encoding="utf-8").read()
            if hdf5_pattern.search(text) and not rel.startswith("src/polescan/bundle/"):
                problems.append(f"{rel}: calls HDF5 outside src/polescan/bundle")
            if cli_pattern.search(text) and not rel.startswith("tools/"):
                problems.append(f"{rel}: parses a command line outside tools/")
            if cgal_pattern.search(text) and not rel.startswith("src/polescan/surface/"):
                problems.append(f"{rel}: uses CGAL outside src/polescan/surface")
            for header, owner in internal_pattern.findall(text):
                if not rel.startswith(f"src/polescan/{owner}/"):
                    problems.append(f"{rel}: includes {header}, internal to module {owner}")
            if rel.startswith("src/polescan/"):
                module = rel.split("/")[2]
                if module not in rank:
                    problems.append(f"{rel}: module {module} is not in the layer list of tests/layering.py")
                    continue
                for used in set(include_pattern.findall(text)):
                    if used == module:
                        continue
                    if used not in rank:
                        problems.append(f"{rel}: includes unknown module {used}")
                    elif used in STAGES and module in STAGES:
                        problems.append(f"{rel}: stage {module} includes stage {used}")
                    elif rank[used] >= rank[module]:
                        problems.append(f"{rel}: {module} includes {used}, which is not below it")
for p in problems:
    print(p)
print(f"layering: {len(problems)} problem(s)")
sys.exit(1 if problems else 0)
