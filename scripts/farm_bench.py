"""The farm benchmark behind `scripts/bench farm` (not a test): a simulated
study of N subjects (POLESCAN_FARM_COUNT, default 6; ANSUR II sampler seed 1,
alternating male and female) and one calibration cylinder through the paper's
rig, processed by the farm at the default options:
- throughput: the whole study from scratch at make -j1 and at make -j2
  (THREADS=1, one stage per core), in subjects per hour;
- latency: one subject added to a calibrated study, end to end at make -j2
  THREADS=2 (what a booth waits for);
- per stage: core-seconds, share, peak memory, and the bytes each subject
  leaves; and what 10,000 subjects cost.
Writes stdout and build/bench/farm.md; the studies stay in build/bench/farm/.

    scripts/bench farm
    POLESCAN_FARM_COUNT=12 scripts/bench farm
"""
import json
import os
import shutil
import subprocess
import sys
import time

root = sys.argv[1]
count = int(os.environ.get("POLESCAN_FARM_COUNT", "6"))
bin_dir = os.path.join(root, "build", "bin")
base = os.path.join(root, "build", "bench", "farm")
rig = os.path.join(root, "datasets", "rigs", "yamauchi2007.json")
lines = []
STAGES = ["decode", "calibrate", "fuse", "poisson", "fit", "measure"]


def report(line=""):
    print(line, flush=True)
    lines.append(line)


def tool(name):
    return os.path.join(bin_dir, "polescan-" + name)


def stage_runs(study):
    """(stage, unit) -> run record of every stage run."""
    runs = {}
    for top, _, files in os.walk(os.path.join(study, "work")):
        for n in files:
            if n.endswith(".run.json"):
                r = json.load(open(os.path.join(top, n)))
                runs[(r["stage"], r["unit"])] = r
    return runs


def timed_make(study, *args):
    start = time.monotonic()
    r = subprocess.run(["make", "-C", study, "--no-print-directory", *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"make {' '.join(args)} in {study} failed:\n{r.stdout[-2000:]}{r.stderr[-2000:]}")
    return time.monotonic() - start


def new_study(path, stems):
    shutil.rmtree(path, ignore_errors=True)
    subprocess.run([tool("farm"), "init", path], check=True, capture_output=True)
    for s in stems:
        os.link(os.path.join(captures, s + ".h5"), os.path.join(path, "captures", s + ".h5"))
    shutil.copy(os.path.join(captures, "subjects.csv"), os.path.join(path, "subjects.csv"))


# ---- the captures (made once, kept) ----
captures = os.path.join(base, "captures")
os.makedirs(captures, exist_ok=True)
jobs = []
if not os.path.exists(os.path.join(captures, "cyl.h5")):
    jobs.append([tool("acquire"), "--rig", rig, "--cylinder", "--subject-id", "cylinder", "--session-id", "bench",
                 "--out", os.path.join(captures, "cyl.h5"), "--truth", os.path.join(base, "truth", "cyl")])
stems = [f"S{i:04d}" for i in range(count + 1)]  # the last one is the latency subject
with open(os.path.join(captures, "subjects.csv"), "w") as f:
    f.write("subject_id,sex\n" + "".join(f"{s},{'male' if i % 2 == 0 else 'female'}\n" for i, s in enumerate(stems)))
for i, s in enumerate(stems):
    if not os.path.exists(os.path.join(captures, s + ".h5")):
        jobs.append([tool("acquire"), "--rig", rig, "--sample", str(i), "--seed", "1", "--sex",
                     "male" if i % 2 == 0 else "female", "--session-id", "bench", "--subject-id", s,
                     "--out", os.path.join(captures, s + ".h5"), "--truth", os.path.join(base, "truth", s)])
for k in range(0, len(jobs), 2):
    procs = [subprocess.Popen(j, stdout=subprocess.DEVNULL) for j in jobs[k:k + 2]]
    if any(p.wait() != 0 for p in procs):
        raise SystemExit("acquisition failed")

report(f"## The farm: {count} subjects and one calibration cylinder, the paper's rig, default options")
report("")
walls = {}
for j in (1, 2):
    study = os.path.join(base, f"j{j}")
    new_study(study, ["cyl"] + stems[:count])
    walls[j] = timed_make(study, f"-j{j}", "THREADS=1")
    runs = stage_runs(study)
    report(f"make -j{j} THREADS=1: {walls[j]:.1f} s for {count} subjects and the calibration, "
           f"{3600 * count / walls[j]:.0f} subjects per hour")
report("")

# Per stage, from the -j1 run (one stage at a time: its time is its own).
runs = stage_runs(os.path.join(base, "j1"))
sizes = {"capture": [], "range.h5": [], "cloud.ply": [], "mesh.ply": [], "fit.ply": [], "fit.json": [],
         "measurements": []}
for s in stems[:count]:
    d = os.path.join(base, "j1", "work", s)
    sizes["capture"].append(os.path.getsize(os.path.join(captures, s + ".h5")))
    for n in ("range.h5", "cloud.ply", "mesh.ply", "fit.ply", "fit.json"):
        sizes[n].append(os.path.getsize(os.path.join(d, n)))
    sizes["measurements"].append(os.path.getsize(os.path.join(d, "measurements.json")) +
                                 os.path.getsize(os.path.join(d, "measurements.csv")))
per_subject = {st: [r["seconds"] for (stage, unit), r in runs.items() if stage == st and unit in stems[:count]]
               for st in STAGES}
peak = {st: max([r["max_rss_mb"] for (stage, _), r in runs.items() if stage == st] or [0]) for st in STAGES}
session_s = sum(r["seconds"] for (stage, unit), r in runs.items() if unit == "cyl" or stage == "calibrate")
subject_total = sum(sum(v) / len(v) for v in per_subject.values() if v)
report("| stage | core-seconds per subject (median) | share | peak memory MB |")
report("|---|---|---|---|")
for st in STAGES:
    v = sorted(per_subject[st])
    if not v:
        continue
    mean = sum(v) / len(v)
    report(f"| {st} | {v[len(v) // 2]:.2f} | {100 * mean / subject_total:.0f} % | {peak[st]:.0f} |")
report(f"| calibration (once per session: decode + calibrate) | {session_s:.2f} | | {peak['calibrate']:.0f} |")
report("")
report(f"One subject: {subject_total:.1f} core-seconds in all (THREADS=1).")
report("")
report("| file per subject | MB (mean) |")
report("|---|---|")
for n, v in sizes.items():
    report(f"| {n} | {sum(v) / len(v) / 1e6:.2f} |")
total_mb = sum(sum(v) / len(v) for v in sizes.values()) / 1e6
report(f"| all | {total_mb:.1f} |")
report("")

# Latency: one subject dropped into a calibrated study.
study = os.path.join(base, "latency")
new_study(study, ["cyl"])
timed_make(study, "-j2", "THREADS=2")
os.link(os.path.join(captures, stems[count] + ".h5"), os.path.join(study, "captures", stems[count] + ".h5"))
latency = timed_make(study, "-j2", "THREADS=2")
lat_runs = stage_runs(study)
lat_peak = max(r["max_rss_mb"] for (stage, unit), r in lat_runs.items() if unit == stems[count])
report(f"One subject added to a calibrated study, make -j2 THREADS=2: {latency:.1f} s end to end (goal 15 s); "
       f"largest stage {lat_peak:.0f} MB (poisson-mesh and fit-model run side by side: at most "
       f"{peak['poisson'] + peak['fit']:.0f} MB together; goal 2 GB).")
report("")
per_hour_node = 3600 * count / walls[2]
report("10,000 subjects (at the -j2 throughput of a 2-core node, "
       f"{per_hour_node:.0f} subjects per hour): "
       + ", ".join(f"{n} node(s) {10000 / (per_hour_node * n):.1f} h" for n in (1, 10, 100))
       + f"; {10000 * subject_total / 3600:.0f} core-hours, {10000 * total_mb / 1e6:.2f} TB.")
os.makedirs(os.path.dirname(base), exist_ok=True)
with open(base + ".md", "w") as f:
    f.write("\n".join(lines) + "\n")
