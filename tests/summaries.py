#!/usr/bin/python3
"""Every tool's summary on awkward input reads right: the paper's rig with
every rangefinder in one time slot and one rangefinder turned away from the
subject (an empty view), through acquire, inspect, decode --truth, calibrate,
fuse --truth, poisson-mesh --truth and plan. No share above 100%, and no
statistic of zero points printed as a number (it says "no points", or
leaves the figure out)."""
import json
import os
import re
import subprocess
import sys
import tempfile

from checks import check, finish

acquire, inspect, decode, calibrate, fuse, poisson, plan, rigs, targets = sys.argv[1:10]

# A figure over nothing: a decimal followed by a count of 0 in parentheses,
# or a zero count on the same line as a mean, RMS, median, percentile or max.
ZERO_STATISTICS = [re.compile(r"\d\.\d+\s*\(\s*0\s*\)"),
                   re.compile(r"(^|[\s(:])0 (points|vertices|samples|pairs)\b.*\b(mean|RMS|median|p9\d|max)\b\s*[\d.]"),
                   re.compile(r"\b(mean|RMS|median|p9\d|max)\b\s*[\d.]+[^()\n]*\(0 (points|vertices|samples)\)")]


def run(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, f"{os.path.basename(str(args[0]))} exits 0 {r.stderr.strip()[-300:]}")
    return r.stdout + r.stderr


def read_right(tool, text):
    shares = [float(p) for p in re.findall(r"(-?\d+(?:\.\d+)?)\s*%", text)]
    check(all(0 <= p <= 100 for p in shares), f"{tool}: every share within 0-100% (largest {max(shares, default=None)})")
    bad = [line for line in text.splitlines() if any(p.search(line) for p in ZERO_STATISTICS)]
    check(not bad, f"{tool}: no statistic over zero points printed as a number: {bad[:3]}")


with tempfile.TemporaryDirectory() as work:
    w = lambda name: os.path.join(work, name)
    rig = json.load(open(os.path.join(rigs, "yamauchi2007.json")))
    # The rig keeps its id: the session's mounting errors (drawn per rig and session) stay those of the cylinder's
    # capture through the 4-slot rig, whose calibration the fuse uses (a cylinder in one slot is too interfered).
    rig["time_slots"] = 1
    for rf in rig["rangefinders"]:
        rf["time_slot"] = 0
    away = json.loads(json.dumps(rig))
    away["rangefinders"][0]["pan_deg"] += 180  # P1-1 looks away from the subject: its view is empty
    json.dump(away, open(w("away.json"), "w"))

    text = run(acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--cylinder", "--session-id", "s", "--out", w("cyl.h5"), "--truth",
               w("cyl-truth"))
    read_right("acquire (cylinder)", text)
    run(decode, w("cyl.h5"), "--out", w("cyl-range.h5"))
    text = run(calibrate, w("cyl-range.h5"), "--target", os.path.join(targets, "yamauchi2007-cylinder.json"), "--out",
               w("cal.json"), "--truth", w("cyl-truth"))
    read_right("calibrate", text)

    text = run(acquire, "--rig", w("away.json"), "--sample", "0", "--seed", "1", "--session-id", "s", "--out", w("s.h5"),
               "--truth", w("truth"))
    read_right("acquire", text)
    read_right("inspect (capture)", run(inspect, w("s.h5")))
    text = run(decode, w("s.h5"), "--out", w("s-range.h5"), "--truth", w("truth"))
    check("P1-1 has no valid pixel" in text, "decode says the turned-away view is empty")
    empty = [line for line in text.splitlines() if line.strip().startswith("P1-1")]
    read_right("decode", text)
    read_right("inspect (range)", run(inspect, w("s-range.h5")))
    text = run(fuse, w("s-range.h5"), "--calibration", w("cal.json"), "--out", w("cloud.ply"), "--truth", w("truth"))
    read_right("fuse", text)
    text = run(poisson, w("cloud.ply"), "--out", w("mesh.ply"), "--depth", "8", "--truth", w("truth"))
    read_right("poisson-mesh", text)
    text = run(plan, w("away.json"))
    read_right("plan", text)
    check(re.search(r"the rig's own 1 slot .*% of the \d+ cm\^2 lit by two projectors or more", text) is not None,
          "plan: one slot's interference as a share of the surface lit twice")

finish()
