#!/usr/bin/python3
"""The farm on a small simulated study (docs/farm.md): the paper's rig, one
calibration session, two subjects (a third and a corrupt one join later),
poisson-mesh at depth 8 to keep it quick. Checks, each by the bytes of the
products (every stage output, calibration and results; summary.json without
its timing) and by which tools ran:
- a second make runs nothing; touched, unchanged inputs run nothing;
- the study at -j1 with 2 threads per tool, in another folder, with make
  killed (kill -9, its whole process group) at a random point and run again,
  gives the -j2 study's bytes and leaves no partial file; a stage's tool killed
  alone fails that stage, and the next make completes it;
- a study copied elsewhere runs nothing and keeps its bytes;
- an option change reruns exactly its stage (poisson-mesh); a subject's sex
  changed in subjects.csv reruns only that subject's measure;
- a new capture is processed alone; a corrupt capture fails alone, with one
  line in results/summary.json and on the terminal, and make exits non-zero;
- polescan-verify finds a deliberately altered output and names its stage;
- through a private Slurm (scripts/slurm-local; needs root), the same bytes.

    farm_study.py BIN_DIR SOURCE_DIR"""
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from checks import WriteWatch, check, finish, sha  # noqa: E402

bin_dir, source = sys.argv[1], sys.argv[2]
farm = os.path.join(bin_dir, "polescan-farm")
rig = os.path.join(source, "datasets", "rigs", "yamauchi2007.json")
RUN_LINE = re.compile(r"^polescan-farm: (.+) (decode|calibrate|fuse|poisson|fit|measure) [0-9.]+ s, ", re.M)
STAGE_OUTPUTS = {"range.h5", "cloud.ply", "mesh.ply", "fit.ply", "fit.json", "measurements.json", "measurements.csv"}


def run(*cmd, cwd=None):
    return subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True)


def make(study, *args):
    r = run("make", "-C", study, "--no-print-directory", *args)
    return r.returncode, r.stdout + r.stderr


def ran(output):
    return sorted(f"{unit} {stage}" for unit, stage in RUN_LINE.findall(output))


def products(study):
    """Relative path -> sha256 of every product (the same set polescan-verify compares)."""
    out = {}
    for top, _, files in os.walk(study):
        rel_top = os.path.relpath(top, study)
        parts = rel_top.split(os.sep)
        for name in files:
            rel = os.path.normpath(os.path.join(rel_top, name))
            keep = (parts[0] == "work" and len(parts) == 2 and parts[1] != "sessions" and name in STAGE_OUTPUTS) or \
                   (parts == ["calibration"] and name.endswith(".json") and ".partial-" not in name) or \
                   (parts == ["results"] and name in ("measurements.csv", "iso20685.json", "iso20685.md"))
            if keep:
                out[rel] = hashlib.sha256(open(os.path.join(top, name), "rb").read()).hexdigest()
    summary = os.path.join(study, "results", "summary.json")
    if os.path.exists(summary):
        s = json.load(open(summary))
        s.pop("timing", None)
        out["results/summary.json"] = hashlib.sha256(json.dumps(s, sort_keys=True).encode()).hexdigest()
    return out


def partials(study):
    return [os.path.join(t, n) for t, _, files in os.walk(study) for n in files if ".partial-" in n]


def new_study(path, captures):
    r = run(farm, "init", path)
    assert r.returncode == 0, r.stderr
    for stem in captures:
        shutil.copy(os.path.join(src, stem + ".h5"), os.path.join(path, "captures", stem + ".h5"))
        if os.path.isdir(os.path.join(src, "truth", stem)):
            shutil.copytree(os.path.join(src, "truth", stem), os.path.join(path, "truth", stem))
    with open(os.path.join(path, "subjects.csv"), "w") as f:
        f.write("subject_id,sex\nS0000,male\nS0001,female\nS0002,male\nS0003,female\n")
    options = os.path.join(path, "options.mk")
    text = open(options).read().replace("POISSON_FLAGS ?=", "POISSON_FLAGS ?= --depth 8")
    open(options, "w").write(text)


work = tempfile.mkdtemp(prefix="polescan-farm-study-")
os.chmod(work, 0o755)  # munged refuses a socket under a folder others cannot search
slurm_dir = os.path.join(work, "slurm")
slurm_started = False
try:
    # ---- captures: a calibration cylinder and three subjects, two at a time ----
    src = os.path.join(work, "src")
    os.makedirs(os.path.join(src, "truth"))
    acquire = os.path.join(bin_dir, "polescan-acquire")
    jobs = [[acquire, "--rig", rig, "--cylinder", "--subject-id", "cylinder", "--session-id", "s1",
             "--out", os.path.join(src, "cyl-s1.h5"), "--truth", os.path.join(src, "truth", "cyl-s1")]]
    for i, sex in enumerate(["male", "female", "male"]):
        stem = f"S{i:04d}"
        jobs.append([acquire, "--rig", rig, "--sample", str(i), "--seed", "3", "--sex", sex, "--session-id", "s1",
                     "--subject-id", stem, "--out", os.path.join(src, stem + ".h5"),
                     "--truth", os.path.join(src, "truth", stem)])
    for pair in (jobs[:2], jobs[2:]):
        procs = [subprocess.Popen(j, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for j in pair]
        for p in procs:
            assert p.wait() == 0, p.stderr.read()
    shutil.rmtree(os.path.join(src, "truth", "cyl-s1"))  # a calibration's truth is not the farm's business

    # ---- A: the study at -j2 ----
    a = os.path.join(work, "a")
    new_study(a, ["cyl-s1", "S0000", "S0001"])
    # Raw captures are never harmed: watched through every make of A, compared at the end.
    raw = {os.path.join(a, "captures", s + ".h5"): sha(os.path.join(src, s + ".h5")) for s in ("cyl-s1", "S0000", "S0001")}
    probe = os.path.join(work, "probe")
    open(probe, "w").close()
    probe_watch = WriteWatch([probe])
    os.link(probe, probe + "-link")
    open(probe + "-link", "r+b").close()  # opened for writing through another link, nothing written
    check(probe_watch.events() == [probe + ": opened for writing"], "the write watch sees an open for writing")
    probe_watch.close()
    raw_watch = WriteWatch(list(raw))
    start = time.monotonic()
    rc, out = make(a, "-j2")
    first_seconds = time.monotonic() - start
    expected = sorted(["cyl-s1 decode", "session s1 calibrate"] +
                      [f"{s} {st}" for s in ("S0000", "S0001") for st in ("decode", "fuse", "poisson", "fit", "measure")])
    check(rc == 0 and ran(out) == expected, f"A at -j2: every stage once, exit 0 ({first_seconds:.0f} s): {ran(out)}")
    rows = open(os.path.join(a, "results", "measurements.csv")).read().splitlines()
    check(len(rows) == 3 and all(",ok," in r for r in rows[1:]) and "stature_mm" in rows[0],
          f"results/measurements.csv: a row per subject: {rows[:1]}")
    summary = json.load(open(os.path.join(a, "results", "summary.json")))
    check(summary["completed"] == 2 and summary["failed"] == 0 and "fit" in summary["timing"]["stages"],
          "results/summary.json: 2 completed, per-stage times")
    iso = json.load(open(os.path.join(a, "results", "iso20685.json")))
    check(any(m["measurement"] == "stature" and m["n"] == 2 for m in iso["measurements"]),
          "results/iso20685.json: the truth's errors judged")
    reference = products(a)
    check(len(reference) >= 18, f"{len(reference)} products")

    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == [], f"a second make runs nothing: {ran(out)}")
    for root_dir, _, files in os.walk(os.path.join(a, "captures")):
        for n in files:
            os.utime(os.path.join(root_dir, n))
    for n in ("template/body_template.ply", "subjects.csv", "target.json", "options.mk"):
        os.utime(os.path.join(a, n))
    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == [] and products(a) == reference,
          f"touched, unchanged inputs run nothing and change no byte: {ran(out)}")

    # ---- B: elsewhere, -j1, 2 threads a tool, make killed at a random point ----
    b = os.path.join(work, "deeper", "folder", "b")
    os.makedirs(os.path.dirname(b))
    new_study(b, ["cyl-s1", "S0000", "S0001"])
    delay = random.Random(20685).uniform(4, 14)
    p = subprocess.Popen(["make", "-C", b, "-j1", "THREADS=2"], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(delay)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    killed_during = [f for f in os.listdir(os.path.join(b, "work")) if not f.startswith(".")]
    rc, out = make(b, "-j1", "THREADS=2")
    check(rc == 0 and products(b) == reference,
          f"B (-j1, 2 threads, another folder, make killed after {delay:.1f} s, run again): A's bytes")
    check(partials(b) == [], f"B: no partial file left: {partials(b)}")

    # A stage's tool killed alone: the stage fails, the next make completes it.
    p = subprocess.Popen(["make", "-C", b, "-j1", "POISSON_FLAGS=--depth 7"], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline and p.poll() is None:
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
                if cmd and cmd[0].endswith(b"polescan-poisson-mesh") and os.readlink(f"/proc/{pid}/cwd") == b:
                    victim = int(pid)
                    break
            except OSError:
                pass
        time.sleep(0.05)
    if victim:
        time.sleep(0.3)
        os.kill(victim, signal.SIGKILL)
    out, _ = p.communicate()
    check(victim is not None and p.returncode != 0 and "killed by signal 9" in out,
          "a poisson-mesh killed alone: its stage fails, make exits non-zero")
    rc, out = make(b, "-j1", "POISSON_FLAGS=--depth 7")
    check(rc == 0 and "poisson" in " ".join(ran(out)), f"the next make completes it: {ran(out)}")
    rc, out = make(b, "-j1")
    check(rc == 0 and products(b) == reference and ran(out) == ["S0000 poisson", "S0001 poisson"],
          f"back to the study's options: poisson again, A's bytes: {ran(out)}")
    rc, out = make(b, "-j2", "FUSE_FLAGS=--merge-cell-mm 2.5")
    check(rc == 0 and ran(out) == [f"{s} {st}" for s in ("S0000", "S0001") for st in ("fit", "fuse", "measure", "poisson")],
          f"a fuse option: fuse and every stage after it, not decode nor calibrate: {ran(out)}")

    # ---- C: A copied elsewhere ----
    c = os.path.join(work, "c")
    shutil.copytree(a, c, symlinks=True)
    rc, out = make(c, "-j2")
    check(rc == 0 and ran(out) == [] and products(c) == reference, f"a copied study runs nothing, same bytes: {ran(out)}")

    # ---- options and subjects ----
    rc, out = make(a, "-j2", "POISSON_FLAGS=--depth 7")
    check(rc == 0 and ran(out) == ["S0000 poisson", "S0001 poisson"], f"an option change: only its stage: {ran(out)}")
    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == ["S0000 poisson", "S0001 poisson"] and products(a) == reference,
          f"and back: the same bytes as before: {ran(out)}")
    csv_path = os.path.join(a, "subjects.csv")
    original_csv = open(csv_path).read()
    open(csv_path, "w").write(original_csv.replace("S0001,female", "S0001,male"))
    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == ["S0001 measure"], f"a subject's sex changed: only its measure: {ran(out)}")
    open(csv_path, "w").write(original_csv)
    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == ["S0001 measure"] and products(a) == reference, f"and back: {ran(out)}")

    # ---- a new capture, then a corrupt one ----
    shutil.copy(os.path.join(src, "S0002.h5"), os.path.join(a, "captures", "S0002.h5"))
    shutil.copytree(os.path.join(src, "truth", "S0002"), os.path.join(a, "truth", "S0002"))
    rc, out = make(a, "-j2")
    check(rc == 0 and ran(out) == [f"S0002 {st}" for st in ("decode", "fit", "fuse", "measure", "poisson")],
          f"a new capture is processed alone: {ran(out)}")
    before = products(a)
    data = open(os.path.join(src, "S0000.h5"), "rb").read()
    open(os.path.join(a, "captures", "S0003.h5"), "wb").write(data[:len(data) // 2])
    rc, out = make(a, "-j2")
    summary = json.load(open(os.path.join(a, "results", "summary.json")))
    failures = summary["failures"]
    check(rc != 0 and summary["completed"] == 3 and len(failures) == 1 and
          failures[0]["capture"] == "captures/S0003.h5" and "\n" not in failures[0]["line"] and
          "S0003.h5" in failures[0]["line"], f"a truncated capture fails alone, one line: {failures}")
    check(out.count("FAILED captures/S0003.h5") == 1 and ran(out) == [], "  and one line on the terminal")
    after = products(a)
    check(all(after.get(k) == v for k, v in before.items() if not k.startswith("results/")),
          "  every other subject's products unchanged")
    os.remove(os.path.join(a, "captures", "S0003.h5"))
    check(raw_watch.events() == [] and all(sha(p) == d for p, d in raw.items()),
          "no tool opened a capture for writing over every make of A, and every capture keeps its bytes")
    raw_watch.close()

    # ---- polescan-verify ----
    c_watch = WriteWatch([os.path.join(c, "captures", s + ".h5") for s in ("cyl-s1", "S0000", "S0001")])
    r = run(os.path.join(bin_dir, "polescan-verify"), c, "--jobs", "2")
    check(r.returncode == 0 and "0 differ" in r.stdout, f"polescan-verify of an untouched study: nothing differs "
          f"({r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr})")
    fit_json = os.path.join(c, "work", "S0001", "fit.json")
    doc = json.load(open(fit_json))
    doc["landmarks_mm"]["vertex"][2] += 1.0
    open(fit_json, "w").write(json.dumps(doc, indent=1) + "\n")
    r = run(os.path.join(bin_dir, "polescan-verify"), c, "--jobs", "2")
    differs = [l for l in r.stdout.splitlines() if l.startswith("DIFFERS")]
    check(r.returncode == 3 and len(differs) == 1 and "work/S0001/fit.json (stage fit, S0001)" in differs[0] and
          "changed after it was made" in differs[0], f"polescan-verify names the altered output's stage: {differs}")
    check(c_watch.events() == [], "polescan-verify opened no capture for writing (its scratch study links them)")
    c_watch.close()

    # ---- a full disk: a study on a small tmpfs, captures linked from outside ----
    if os.geteuid() != 0:
        print("skip the full disk: mounting a small tmpfs needs root")
    else:
        e = os.path.join(work, "full")
        os.makedirs(e)
        room = sum(os.path.getsize(os.path.join(a, f)) for f in
                   ("work/cyl-s1/range.h5", "work/S0000/range.h5", "template/body_template.ply",
                    "template/body_template.json", "target.json", "rig.json")) + 6 * 2 ** 20
        mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={room}", "tmpfs", e]).returncode == 0
        check(mounted, f"a {room / 2 ** 20:.0f} MiB tmpfs mounted")
        if mounted:
            try:
                study = os.path.join(e, "s")
                r = run(farm, "init", study)
                for stem in ("cyl-s1", "S0000"):
                    os.symlink(os.path.join(src, stem + ".h5"), os.path.join(study, "captures", stem + ".h5"))
                shutil.copy(os.path.join(a, "subjects.csv"), study)
                rc, out = make(study, "-j1")
                summary = json.load(open(os.path.join(study, "results", "summary.json")))
                failures = summary["failures"]
                check(rc != 0 and len(failures) == 1 and failures[0]["stage"] == "fuse" and
                      "No space left on device" in failures[0]["line"],
                      f"a full disk: the stage that met it fails with one clear line: {failures}")
                check(partials(study) == [] and not os.path.exists(os.path.join(study, "work", "S0000", "cloud.ply")),
                      f"  and leaves nothing half-written: {partials(study)}")
                valid = run(os.path.join(bin_dir, "polescan-inspect"), "--validate",
                            os.path.join(study, "work", "S0000", "range.h5"))
                check(valid.returncode == 0, "  the outputs before it are whole (range.h5 validates)")
            finally:
                subprocess.run(["umount", e])

    # ---- the same study through Slurm ----
    if os.geteuid() != 0:
        print("skip Slurm: a private Slurm needs root here (../shared/SLURM.md)")
    else:
        r = run(os.path.join(source, "scripts", "slurm-local"), "start", slurm_dir)
        check(r.returncode == 0 and r.stdout.startswith("export SLURM_CONF="), f"slurm-local start: {r.stderr[-300:]}")
        if r.returncode == 0:
            slurm_started = True
            os.environ["SLURM_CONF"] = r.stdout.strip().split("=", 1)[1]
            d = os.path.join(work, "d")
            new_study(d, ["cyl-s1", "S0000", "S0001"])
            rc, out = make(d, "-j2", "SLURM=1")
            check(rc == 0 and products(d) == reference, f"through srun (SLURM=1): the local study's bytes: {ran(out)}")
finally:
    if slurm_started:
        subprocess.run([os.path.join(source, "scripts", "slurm-local"), "stop", slurm_dir])
    shutil.rmtree(work, ignore_errors=True)
finish()
