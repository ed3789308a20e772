#!/usr/bin/python3
"""Every tool's summary on awkward input reads right: the paper's rig with
every rangefinder in one time slot and one rangefinder turned away from the
subject (an empty view), through acquire, inspect, decode --truth, calibrate,
fuse --truth, poisson-mesh --truth and plan. No share above 100%, and no
statistic of zero points printed as a number (it says "no points", or
leaves the figure out); the same in each tool's --summary JSON (shares in
[0, 1], a statistic over nothing null), which is where the figures are read."""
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


# In a summary object, the count each statistic is over (the first of those present).
STATISTIC_COUNTS = {"rms_1m_mm": ("near_1m",), "seam_median_mm": ("seam_pairs",), "seam_p95_mm": ("seam_pairs",),
                    "mean_abs_deviation_mm": ("values",)}
for statistic in ("mean_mm", "rms_mm", "sd_mm", "p99_mm", "max_mm"):
    STATISTIC_COUNTS[statistic] = ("sub_stripe", "points", "count")
summary_count = 0


def run(*args):
    """Runs a tool with --summary; its printed text and its summary's figures."""
    global summary_count
    summary_count += 1
    summary = os.path.join(work, f"summary-{summary_count}.json")
    r = subprocess.run([str(a) for a in args] + ["--summary", summary], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, f"{os.path.basename(str(args[0]))} exits 0 {r.stderr.strip()[-300:]}")
    figures = json.load(open(summary))["figures"] if os.path.exists(summary) else {}
    return r.stdout + r.stderr, figures


def walk(value, path="figures"):
    """(path, object) of every object in a summary's figures."""
    if isinstance(value, dict):
        yield path, value
        for key, item in value.items():
            yield from walk(item, f"{path}.{key}")
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from walk(item, f"{path}[{i}]")


def read_right(tool, printed):
    text, figures = printed
    shares = [float(p) for p in re.findall(r"(-?\d+(?:\.\d+)?)\s*%", text)]
    check(all(0 <= p <= 100 for p in shares), f"{tool}: every share within 0-100% (largest {max(shares, default=None)})")
    bad = [line for line in text.splitlines() if any(p.search(line) for p in ZERO_STATISTICS)]
    check(not bad, f"{tool}: no statistic over zero points printed as a number: {bad[:3]}")
    check(bool(figures), f"{tool}: a summary with figures")
    json_shares = [(f"{path}.{key}", v) for path, obj in walk(figures) for key, v in obj.items()
                   if (key.endswith("_fraction") or key.startswith("seen_by_")) and v is not None]
    check(all(0 <= v <= 1 for _, v in json_shares),
          f"{tool}: every share in the summary within [0, 1] {[s for s in json_shares if not 0 <= s[1] <= 1][:3]}")
    over_nothing = []
    for path, obj in walk(figures):
        for statistic, counts in STATISTIC_COUNTS.items():
            count = next((c for c in counts if c in obj), None)
            if statistic in obj and count is not None and obj[count] == 0 and obj[statistic] is not None:
                over_nothing.append(f"{path}.{statistic}")
    check(not over_nothing, f"{tool}: no statistic over zero values in the summary as a number: {over_nothing[:3]}")
    return figures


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

    printed = run(acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--cylinder", "--session-id", "s", "--out", w("cyl.h5"), "--truth",
               w("cyl-truth"))
    read_right("acquire (cylinder)", printed)
    run(decode, w("cyl.h5"), "--out", w("cyl-range.h5"))
    printed = run(calibrate, w("cyl-range.h5"), "--target", os.path.join(targets, "yamauchi2007-cylinder.json"), "--out",
               w("cal.json"), "--truth", w("cyl-truth"))
    read_right("calibrate", printed)

    printed = run(acquire, "--rig", w("away.json"), "--sample", "0", "--seed", "1", "--session-id", "s", "--out", w("s.h5"),
               "--truth", w("truth"))
    read_right("acquire", printed)
    read_right("inspect (capture)", run(inspect, w("s.h5")))
    text, figures = run(decode, w("s.h5"), "--out", w("s-range.h5"), "--truth", w("truth"))
    check("P1-1 has no valid pixel" in text, "decode says the turned-away view is empty")
    check(figures.get("empty_rangefinders") == ["P1-1"], "decode's summary lists the turned-away view as empty")
    read_right("decode", (text, figures))
    read_right("inspect (range)", run(inspect, w("s-range.h5")))
    printed = run(fuse, w("s-range.h5"), "--calibration", w("cal.json"), "--out", w("cloud.ply"), "--truth", w("truth"))
    read_right("fuse", printed)
    printed = run(poisson, w("cloud.ply"), "--out", w("mesh.ply"), "--depth", "8", "--truth", w("truth"))
    read_right("poisson-mesh", printed)
    text, figures = run(plan, w("away.json"))
    read_right("plan", (text, figures))
    check(re.search(r"the rig's own 1 slot .*% of the \d+ cm\^2 lit by two projectors or more", text) is not None,
          "plan: one slot's interference as a share of the surface lit twice")
    own = figures["bodies"][0]["rig_schedule"] if figures else {}
    check(own.get("num_slots") == 1 and own.get("multiply_lit_mm2", 0) > 0,
          f"plan's summary: the rig's own one slot, with surface lit twice: {own}")

finish()
