"""The study benchmark behind `scripts/bench study` (not a test): N subjects
drawn by the ANSUR II sampler (alternating male and female), the paper's rig
with default noise and sway, one calibration session from the cylinder; each
subject through acquire, decode, fuse, fit-model and measure against the
generator's truth (fit-model takes the cloud; poisson-mesh has its own
benchmarks). Writes the ISO 20685-1 table (per
measurement: N, mean error, SD, 95 % confidence interval of the mean, the
maximum allowable error, pass or fail), the fit-accuracy table per region,
and per-subject times, to stdout and build/bench/study.md; the subjects'
files stay in build/bench/study/ (POLESCAN_STUDY_DIR: elsewhere; the table
then goes to DIR.md). A subject's capture, truth, range bundle and cloud are
kept and reused while their files exist (a stage runs again when its output
is missing or a stage before it ran); fit-model and measure
run again every time (seconds per subject), so a changed fit is measured on
the same scans.

    scripts/bench study                  74 subjects, seed 1
    POLESCAN_STUDY_COUNT=6 POLESCAN_STUDY_SEED=2 POLESCAN_STUDY_DIR=/tmp/s2 scripts/bench study
"""
import json
import math
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study_rig_limits import rig_limits  # noqa: E402

root = sys.argv[1]
count = int(os.environ.get("POLESCAN_STUDY_COUNT", "74"))
seed = os.environ.get("POLESCAN_STUDY_SEED", "1")
bin_dir = os.path.join(root, "build", "bin")
work = os.environ.get("POLESCAN_STUDY_DIR", os.path.join(root, "build", "bench", "study")).rstrip("/")
rig = os.path.join(root, "datasets", "rigs", "yamauchi2007.json")
os.makedirs(work, exist_ok=True)
lines = []

# ISO 20685-1 maximum allowable errors (mm): heights, small girths and breadths 4; segment lengths and depths 5;
# large girths (chest or bust, waist, hip; the under-bust counted with them, a trunk girth of the same size) 9.
ALLOWED = {"stature": 4, "cervicale_height": 4, "waist_height": 4, "crotch_height": 4, "shoulder_breadth": 4,
           "neck_girth": 4, "thigh_girth": 4, "knee_girth": 4, "calf_girth": 4, "ankle_girth": 4,
           "upper_arm_girth": 4, "wrist_girth": 4, "arm_length": 5, "chest_girth": 9, "under_bust_girth": 9,
           "waist_girth": 9, "hip_girth": 9}


def report(line=""):
    print(line, flush=True)
    lines.append(line)


def timed(command, log):
    start = time.monotonic()
    with open(log, "w") as out:
        child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(child.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"failed: {' '.join(command)} (see {log})")
    return time.monotonic() - start, usage.ru_maxrss / 1024.0


def tool(name):
    return os.path.join(bin_dir, "polescan-" + name)


def t975(df):
    """The 97.5th percentile of Student's t (Cornish-Fisher expansion; within 0.001 for df >= 5)."""
    z = 1.959963984540054
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    return z + g1 / df + g2 / df ** 2 + g3 / df ** 3


cal = os.path.join(work, "calibration")
os.makedirs(cal, exist_ok=True)
if not os.path.exists(os.path.join(cal, "cal.json")):
    timed([tool("acquire"), "--rig", rig, "--cylinder", "--session-id", "study", "--subject-id", "cylinder",
           "--out", os.path.join(cal, "cyl.h5"), "--truth", os.path.join(cal, "truth")], os.path.join(cal, "acquire.log"))
    timed([tool("decode"), os.path.join(cal, "cyl.h5"), "--out", os.path.join(cal, "range.h5")],
          os.path.join(cal, "decode.log"))
    timed([tool("calibrate"), os.path.join(cal, "range.h5"), "--target",
           os.path.join(root, "datasets", "targets", "yamauchi2007-cylinder.json"), "--out", os.path.join(cal, "cal.json")],
          os.path.join(cal, "calibrate.log"))

errors = {}          # measurement -> [error]
regions = {}         # region -> [(count, mean, p99)]
captured = []        # (mean, p99) per subject
landmarks_within = []
times = []
for i in range(count):
    sex = "male" if i % 2 == 0 else "female"
    sid = f"S{i:04d}"
    d = os.path.join(work, sid)
    os.makedirs(d, exist_ok=True)
    p = lambda name: os.path.join(d, name)
    # A stage runs when its output is missing or a stage before it ran.
    rerun = not os.path.exists(p("capture.h5")) or not os.path.exists(p("truth/truth.json"))
    if rerun:
        timed([tool("acquire"), "--rig", rig, "--sample", str(i), "--seed", seed, "--sex", sex, "--session-id", "study",
               "--subject-id", sid, "--out", p("capture.h5"), "--truth", p("truth")], p("acquire.log"))
    rerun = rerun or not os.path.exists(p("range.h5"))
    if rerun:
        timed([tool("decode"), p("capture.h5"), "--out", p("range.h5")], p("decode.log"))
    rerun = rerun or not os.path.exists(p("cloud.ply"))
    if rerun:
        timed([tool("fuse"), p("range.h5"), "--calibration", os.path.join(cal, "cal.json"), "--out", p("cloud.ply")],
              p("fuse.log"))
    fit_s, fit_mb = timed([tool("fit-model"), p("cloud.ply"), "--out", p("fit.ply"), "--landmarks", p("fit.json"),
                           "--truth", p("truth")], p("fit.log"))
    m_s, m_mb = timed([tool("measure"), p("fit.ply"), "--scan", p("cloud.ply"), "--sex", sex, "--out", p("m.json"),
                       "--truth", p("truth")], p("measure.log"))
    times.append({"fit_s": fit_s, "fit_mb": fit_mb, "measure_s": m_s, "measure_mb": m_mb})
    for row in json.load(open(p("m.json")))["measurements"]:
        if "error_mm" in row:
            errors.setdefault(row["measurement"], []).append(row["error_mm"])
    truth = json.load(open(p("fit.json")))["truth"]
    captured.append((truth["captured"]["mean_mm"], truth["captured"]["p99_mm"]))
    for r in truth["regions"]:
        if r["count"]:
            regions.setdefault(r["region"], []).append((r["count"], r["mean_mm"], r["p99_mm"]))
    landmarks_within.append(sum(1 for l in truth["landmarks"] if l["error_mm"] <= 10) / max(1, len(truth["landmarks"])))
    print(f"{sid} done", flush=True)

report(f"## The study: {count} subjects (ANSUR II sampler, seed {seed}, alternating male and female), the paper's rig")
report("")
report("ISO 20685-1: the 95 % confidence interval of the mean error (scan-derived minus truth) must lie within "
       "+- the maximum allowable error.")
report("")
report("| measurement | N | mean error mm | SD mm | 95 % CI of the mean mm | allowed mm | verdict |")
report("|---|---|---|---|---|---|---|")
passed = 0
order = ["stature", "cervicale_height", "waist_height", "crotch_height", "arm_length", "shoulder_breadth",
         "neck_girth", "chest_girth", "under_bust_girth", "waist_girth", "hip_girth", "thigh_girth", "knee_girth",
         "calf_girth", "ankle_girth", "upper_arm_girth", "wrist_girth"]
for key in order:
    e = errors.get(key, [])
    n = len(e)
    if n < 2:
        report(f"| {key} | {n} | | | | {ALLOWED[key]} | too few |")
        continue
    mean = sum(e) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in e) / (n - 1))
    half = t975(n - 1) * sd / math.sqrt(n)
    ok = -ALLOWED[key] <= mean - half and mean + half <= ALLOWED[key]
    passed += ok
    report(f"| {key} | {n} | {mean:+.2f} | {sd:.2f} | [{mean - half:+.2f}, {mean + half:+.2f}] | {ALLOWED[key]} | "
           f"{'pass' if ok else 'FAIL'} |")
report("")
report(f"{passed} of {len(order)} measurements pass.")
report("")
report("### The fit against the true surface, over the captured area (mm)")
report("")
report("| region | subjects | mean of means | worst mean | mean of p99 | worst p99 |")
report("|---|---|---|---|---|---|")
report(f"| all | {len(captured)} | {sum(c[0] for c in captured) / len(captured):.3f} | {max(c[0] for c in captured):.3f} | "
       f"{sum(c[1] for c in captured) / len(captured):.3f} | {max(c[1] for c in captured):.3f} |")
for region, rows in regions.items():
    report(f"| {region} | {len(rows)} | {sum(r[1] for r in rows) / len(rows):.3f} | {max(r[1] for r in rows):.3f} | "
           f"{sum(r[2] for r in rows) / len(rows):.3f} | {max(r[2] for r in rows):.3f} |")
report("")
report(f"Landmarks within 10 mm of the truth: {100 * sum(landmarks_within) / len(landmarks_within):.0f} % on average.")
report("")
fit_s = sorted(t["fit_s"] for t in times)
both = sorted(t["fit_s"] + t["measure_s"] for t in times)
report(f"fit-model + measure per subject: median {both[len(both) // 2]:.2f} s, worst {both[-1]:.2f} s "
       f"(fit-model alone median {fit_s[len(fit_s) // 2]:.2f} s); peak memory {max(t['fit_mb'] for t in times):.0f} MB "
       f"(fit-model), {max(t['measure_mb'] for t in times):.0f} MB (measure).")
limits = rig_limits(work)
if limits:
    report("")
    report("### What the rig's clouds cannot show (measurements there come from the template's extrapolation)")
    report("")
    for line in limits:
        report(line)
with open(work + ".md", "w") as f:
    f.write("\n".join(lines) + "\n")
