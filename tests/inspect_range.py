#!/usr/bin/python3
"""polescan-inspect on range bundles: a summary per rangefinder with the mask
counts, --json with the same numbers, --validate accepting a sample and naming
the offending path of one broken with h5py (a point whose mask says invalid).
  inspect_range.py POLESCAN_INSPECT SAMPLE.h5 WORK_DIR"""
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

inspect, sample, work = sys.argv[1], sys.argv[2], sys.argv[3]
failures = []


def expect(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def run(*args):
    return subprocess.run([inspect, *args], capture_output=True, text=True)


with h5py.File(sample, "r") as f:
    ids = [x.decode() if isinstance(x, bytes) else str(x) for x in f["rangefinders"].attrs["ids"]]
    valid = {i: int(np.count_nonzero(f["rangefinders"][i]["mask"][()] == 1)) for i in ids}
    low = {i: int(np.count_nonzero(f["rangefinders"][i]["mask"][()] & 2)) for i in ids}
    # format 1.1: the estimate and reason maps (format/range-bundle.md)
    block = {i: int(np.count_nonzero(f["rangefinders"][i]["estimate"][()] == 5)) for i in ids}
    weak = {i: int(np.count_nonzero((f["rangefinders"][i]["reason"][()] == 6) & (f["rangefinders"][i]["mask"][()] != 1)))
            for i in ids}

summary = run(sample)
expect(summary.returncode == 0 and "polescan range bundle v1.2.0" in summary.stdout, "summary names the format")
for rf_id in ids:
    # Three tables list the rangefinders: counts per mask bit, per estimate, per reason.
    line = [l for l in summary.stdout.splitlines() if l.strip().startswith(rf_id + " ")]
    expect(len(line) == 3 and str(valid[rf_id]) in line[0].split(), f"summary line of {rf_id} shows its valid pixels")
    expect(len(line) == 3 and line[1].split()[1] == str(valid[rf_id]) and line[1].split()[6] == str(block[rf_id]),
           f"estimate line of {rf_id} shows its valid pixels and block codes")
    expect(len(line) == 3 and line[2].split()[6] == str(weak[rf_id]), f"reason line of {rf_id} shows its weak-bit pixels")
expect("per region of the image" in summary.stdout and "bottom right" in summary.stdout, "summary has the region table")

js = json.loads(run(sample, "--json").stdout)
expect(js["type"] == "range-bundle" and [r["id"] for r in js["rangefinders"]] == ids, "--json lists the rangefinders")
expect(all(r["valid_pixels"] == valid[r["id"]] and r["invalid_reasons"]["low_contrast"] == low[r["id"]]
           for r in js["rangefinders"]), "--json counts equal the mask's")
expect(all(r["estimates_and_reasons"]["valid_by_estimate"]["block_code"] == block[r["id"]] and
           r["estimates_and_reasons"]["invalid_by_reason"]["weak_bits"] == weak[r["id"]] and
           sum(g["pixels"] for g in r["estimates_and_reasons"]["regions"]) == r["width"] * r["height"]
           for r in js["rangefinders"]), "--json estimate, reason and region counts equal the maps'")

ok = run(sample, "--validate")
expect(ok.returncode == 0 and ok.stdout.strip() == f"{sample}: valid polescan range bundle", "--validate accepts the sample")

os.makedirs(work, exist_ok=True)
broken = os.path.join(work, "broken-mask.h5")
shutil.copyfile(sample, broken)
with h5py.File(broken, "r+") as f:
    mask = f["rangefinders"][ids[0]]["mask"]
    m = mask[()]
    rows, columns = np.nonzero(m == 1)
    m[rows[0], columns[0]] = 2
    mask[...] = m
bad = run(broken, "--validate")
expected = f"{broken}: /rangefinders/{ids[0]}/xyz_mm: 1 pixel not NaN where the mask says invalid"
expect(bad.returncode == 2 and any(l.startswith(expected) for l in bad.stdout.splitlines()),
       "--validate names the point the mask disowns")
expect(any(l.startswith(f"{broken}: /rangefinders/{ids[0]}: valid_pixels ") for l in bad.stdout.splitlines()),
       "--validate names the stale count")
js = json.loads(run(broken, "--validate", "--json").stdout)
expect(not js["valid"] and any(v["path"] == f"/rangefinders/{ids[0]}/xyz_mm" for v in js["violations"]),
       "--validate --json lists the same violation")
summary = run(broken)
expect(summary.returncode == 0, "the summary reads counts only and still works on the broken file")
print(f"inspect_range: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
