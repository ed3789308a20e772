#!/usr/bin/python3
"""polescan-inspect --validate on every committed fixture: valid ones exit 0,
invalid ones exit 2 and name the offending HDF5 path with the expected message."""
import json
import os
import subprocess
import sys

inspect, folder = sys.argv[1], sys.argv[2]
manifest = json.load(open(os.path.join(folder, "fixtures.json")))
failures = 0
for record in manifest:
    path = os.path.join(folder, record["file"])
    run = subprocess.run([inspect, "--validate", path], capture_output=True, text=True)
    if record["valid"]:
        ok = run.returncode == 0 and "valid polescan capture bundle" in run.stdout
    else:
        expected = f'{path}: {record["expected_path"]}: '
        lines = [l for l in run.stdout.splitlines() if l.startswith(expected) and record["expected_message"] in l]
        ok = run.returncode == 2 and bool(lines)
    print(("ok   " if ok else "FAIL ") + record["file"] + ("" if ok else f"\n{run.stdout}{run.stderr}"))
    failures += not ok
    if not record["valid"]:
        # --json lists the same violations for machines.
        js = json.loads(subprocess.run([inspect, "--validate", "--json", path], capture_output=True, text=True).stdout)
        if js["valid"] or not any(v["path"] == record["expected_path"] for v in js["violations"]):
            print("FAIL --json " + record["file"])
            failures += 1
print(f"{len(manifest) - failures}/{len(manifest)} fixtures behave as specified")
sys.exit(1 if failures else 0)
