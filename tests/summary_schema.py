#!/usr/bin/python3
"""Every tool's --summary FILE.json on small inputs (the tiny2 rig; the
paper's cylinder for polescan-calibrate; a sampled ellipsoid for
polescan-poisson-mesh) validates against
format/summary.schema.json (format/summary.md), names the tool and the
outputs written, and records the options its output's provenance holds; on
bad input nothing is written at the summary's path."""
import json
import os
import subprocess
import sys
import tempfile

from checks import check, finish, nothing_written
from import_inputs import write_calibration, write_capture
from nominal_calibration import calibration_from
from summary_validation import load_schema, validate

bin_dir, surface_data, rigs, targets = sys.argv[1:5]
tool = lambda name: os.path.join(bin_dir, "polescan-" + name)
tiny2 = os.path.join(rigs, "tiny2.json")
schema = load_schema()
seen_tools = set()


def run(name, *args):
    r = subprocess.run([tool(name)] + [str(a) for a in args], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, f"polescan-{name} {' '.join(str(a) for a in args[:2])} exits 0 {r.stderr.strip()[-300:]}")
    return r


def summarised(name, summary, *args):
    """Runs the tool with --summary, validates the file and returns it."""
    run(name, *args, "--summary", summary)
    if not os.path.exists(summary):
        check(False, f"polescan-{name} writes {os.path.basename(summary)}")
        return None
    document = json.load(open(summary))
    errors = validate(document, schema)
    check(not errors, f"polescan-{name}: {os.path.basename(summary)} validates against the schema {errors[:5]}")
    check(document.get("tool") == "polescan-" + name, f"polescan-{name}: the summary names the tool")
    missing = [o["path"] for o in document.get("outputs", []) if not os.path.exists(o["path"])]
    check(not missing, f"polescan-{name}: every output the summary names exists {missing}")
    seen_tools.add(name)
    return document


with tempfile.TemporaryDirectory() as work:
    w = lambda name: os.path.join(work, name)

    # The common options after a subcommand's own.
    summarised("make-fixtures", w("fixtures.json"), "format", "--rig", tiny2, "--out", w("fixtures"))
    card = summarised("make-fixtures", w("card.json"), "test-card", "--rig", tiny2, "--out", w("card.h5"),
                      "--created-utc", "2026-01-01T00:00:00Z")
    if card:
        check(card["options"]["test_card"]["distance_mm"] == 1000, "make-fixtures: the test card's options recorded")

    body = summarised("body", w("body.json"), "--median", "female", "--out", w("body.ply"), "--truth", w("body-truth.json"))
    if body:
        truth = json.load(open(w("body-truth.json")))
        check(body["options"] == truth["provenance"]["options"], "body: the summary's options are the truth's provenance's")
        check(body["figures"]["sex"] == "female" and body["figures"]["faces"] > 1000, "body: the figures are the body's")
    summarised("body", w("body-report.json"), "--report", "--count", "2", "--seed", "3")

    acquire = summarised("acquire", w("acquire.json"), "--rig", tiny2, "--sample", "0", "--seed", "1", "--out",
                         w("s.h5"), "--truth", w("truth"), "--subject-id", "S0")
    if acquire:
        check(acquire["options"]["acquire"]["render"]["blur"]["glare_fraction"] == 0.22,
              "acquire: every rendering option recorded (the glare fraction among them)")
        check(len(acquire["figures"]["views"]) == 2, "acquire: one row per rangefinder")

    summarised("inspect", w("inspect-rig.json"), tiny2)
    summarised("inspect", w("inspect-capture.json"), w("s.h5"))
    summarised("inspect", w("inspect-validate.json"), w("s.h5"), "--validate")

    decode = summarised("decode", w("decode.json"), w("s.h5"), "--out", w("range.h5"), "--truth", w("truth"))
    if decode:
        check(decode["figures"]["valid_points"] == sum(v["valid"] for v in decode["figures"]["views"]),
              "decode: the valid points are the views' sum")
        check(decode["options"]["space_code"]["window_px"] == 3, "decode: the space-code options recorded, nested")
    summarised("inspect", w("inspect-range.json"), w("range.h5"))

    calibration = w("nominal.json")
    calibration_from(w("range.h5"), calibration)
    fuse = summarised("fuse", w("fuse.json"), w("range.h5"), "--calibration", calibration, "--out", w("cloud.ply"),
                      "--truth", w("truth"))
    if fuse:
        check(len(fuse["options"]) == 14 and fuse["options"]["fragment_support_mm"] == 10,
              "fuse: all 14 FuseOptions fields recorded")
        check(fuse["figures"]["points"] == sum(v["output"] for v in fuse["figures"]["views"]),
              "fuse: the cloud's points are the views' output")

    # tiny2's two views of a body are too open a cloud for a quick Poisson solve: an ellipsoid instead.
    subprocess.run([surface_data, "cloud", "--ellipsoid", "90", "70", "50", "--points", "20000", "--seed", "3",
                    "--out", w("ellipsoid.ply"), "--truth", w("ellipsoid-truth.ply")], check=True, capture_output=True)
    summarised("poisson-mesh", w("poisson.json"), w("ellipsoid.ply"), "--out", w("mesh.ply"), "--depth", "6",
               "--no-floor", "--trimmed", w("trimmed.ply"), "--truth", w("ellipsoid-truth.ply"))
    summarised("plan", w("plan.json"), tiny2, "--coverage-only", "--json", w("plan-out.json"))

    images = w("images")
    write_capture(images)
    with open(w("seq.json"), "w") as f:
        f.write('{"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768}\n')
    write_calibration(w("procam.xml"))
    summarised("import", w("import.json"), images, "--sequence", w("seq.json"), "--calibration", w("procam.xml"),
               "--out", w("imported.h5"))

    cylinder_rig = os.path.join(rigs, "yamauchi2007.json")
    run("acquire", "--rig", cylinder_rig, "--cylinder", "--seed", "1", "--out", w("cyl.h5"), "--truth", w("cyl-truth"))
    run("decode", w("cyl.h5"), "--out", w("cyl-range.h5"))
    calibrate = summarised("calibrate", w("calibrate.json"), w("cyl-range.h5"), "--target",
                           os.path.join(targets, "yamauchi2007-cylinder.json"), "--out", w("cal.json"),
                           "--truth", w("cyl-truth"))
    if calibrate:
        cal = json.load(open(w("cal.json")))
        check(calibrate["figures"]["table1"]["bundle_adjusted"]["mean_mm"] == cal["table1"]["bundle_adjusted"]["mean_mm"],
              "calibrate: Table 1 in the summary is the calibration file's")

    subprocess.run([surface_data, "cloud", "--body", "male", "--points", "60000", "--out", w("body-cloud.ply")],
                   check=True, capture_output=True)
    summarised("fit-model", w("fit.json"), w("body-cloud.ply"), "--out", w("fit.ply"), "--landmarks", w("fit-out.json"))
    summarised("measure", w("measure.json"), w("fit.ply"), "--scan", w("body-cloud.ply"), "--landmarks",
               w("fit-out.json"), "--out", w("measurements.json"), "--csv", w("measurements.csv"))
    summarised("make-template", w("template.json"), "--out", w("template.ply"))
    # An empty study: written, gathered, and verified (nothing to recompute).
    summarised("farm", w("farm.json"), "init", w("study"))
    r = subprocess.run([tool("farm"), "results", "--summary", w("farm-results.json")], cwd=w("study"),
                       capture_output=True, text=True)
    check(r.returncode == 0 and json.load(open(w("farm-results.json")))["figures"]["subjects"] == 0,
          f"polescan-farm results of an empty study: 0 subjects {r.stderr.strip()[-200:]}")
    summarised("verify", w("verify.json"), w("study"))

    every = {t[len("polescan-"):] for t in os.listdir(bin_dir) if t.startswith("polescan-")}
    check(seen_tools == every, f"every tool wrote a valid summary (missing: {sorted(every - seen_tools)})")

    # Bad input: exit 2 and nothing at the summary's path.
    bad = w("bad-summary.json")
    r = subprocess.run([tool("decode"), w("no-such.h5"), "--out", w("bad.h5"), "--summary", bad], capture_output=True,
                       text=True)
    check(r.returncode == 2 and nothing_written(bad), "a failed run writes no summary")

    # A document missing a figure, or with a share above 1, fails the schema.
    if fuse:
        broken = json.loads(json.dumps(fuse))
        del broken["figures"]["views"][0]["output"]
        broken["figures"]["truth"]["coverage_fraction"] = 1.5
        errors = validate(broken, schema)
        check(any("output" in e for e in errors) and any("coverage_fraction" in e for e in errors),
              f"the validator names a missing figure and a share above 1: {errors[:4]}")

finish()
