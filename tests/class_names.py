#!/usr/bin/python3
"""No two classes share a name: every class or struct defined at namespace
scope in src/ and tools/ (nested and function-local ones excepted: their
scope names them) has a name no other one has, in any namespace, anonymous
ones included. Two external classes of one name in one binary break the
one-definition rule silently; two internal ones mislead a reader and a
debugger."""
import collections
import os
import re
import sys

root = sys.argv[1]
# The code is laid out with namespaces unindented: a namespace-scope class
# starts at column 0. "class Foo;" is a declaration, "struct Foo::Impl" a
# nested class.
definition = re.compile(r"^(?:class|struct)\s+(?:alignas\([^)]*\)\s+)?([A-Za-z_]\w*)\b(?!\s*::)(?![^\n{]*;\s*$)",
                        re.MULTILINE)
places = collections.defaultdict(list)
for base in ("src", "tools"):
    for folder, _, files in os.walk(os.path.join(root, base)):
        for name in sorted(files):
            if not name.endswith((".cc", ".h", ".inl")):
                continue
            path = os.path.join(folder, name)
            text = open(path, encoding="utf-8").read()
            for match in definition.finditer(text):
                line = text.count("\n", 0, match.start()) + 1
                places[match.group(1)].append(f"{os.path.relpath(path, root)}:{line}")
shared = {n: p for n, p in places.items() if len(p) > 1}
for name, where in sorted(shared.items()):
    print(f"class {name} is defined {len(where)} times: {', '.join(where)}")
print(f"class names: {len(places)} classes, {len(shared)} name(s) shared")
sys.exit(1 if shared else 0)
