#!/usr/bin/python3
"""polescan-fit-model through its command line, on clouds sampled from the
generator's median woman (500,000 points, about the paper's rig's density;
0.25 mm noise, soles and armpits unseen): the fit is the template (closed,
every vertex with its region, curve bits and support), lies within 1 mm mean and 3 mm p99 of the true surface over the captured
area, has the same bytes at 1 and 2 threads, and its JSON carries landmarks
and per-region residuals. Bad input (an empty cloud, an ellipsoid, two people,
a person cut off at the knees, a cloud without normals) gives one line naming
the file, exit 2, and nothing written."""
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

from checks import check, check_refused, finish, read_ply_header

tool, surface_data, measure = sys.argv[1:4]


def run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True)


def read_cloud(path):
    """Header lines and raw vertex records of a binary cloud PLY (float x y z nx ny nz ...)."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    count = int(next(l for l in header if l.startswith("element vertex")).split()[2])
    props = [l.split()[1:] for l in header if l.startswith("property")]
    size = sum({"float": 4, "uchar": 1, "double": 8, "int": 4}[t] for t, _ in props)
    return header, [data[end + i * size:end + (i + 1) * size] for i in range(count)]


def write_cloud(path, header, records):
    lines = [l if not l.startswith("element vertex") else f"element vertex {len(records)}" for l in header]
    with open(path, "wb") as f:
        f.write("\n".join(lines).encode())
        f.write(b"".join(records))


def ply_vertex_properties(path):
    with open(path, "rb") as f:
        return read_ply_header(f)


with tempfile.TemporaryDirectory() as tmp:
    w = lambda name: os.path.join(tmp, name)
    made = run(surface_data, "cloud", "--body", "female", "--points", "500000", "--seed", "3", "--out", w("cloud.ply"),
               "--truth", w("truth.ply"))
    check(made.returncode == 0, f"surface_data made the cloud {made.stderr}")

    one = run(tool, w("cloud.ply"), "--out", w("fit1.ply"), "--landmarks", w("fit1.json"), "--threads", "1")
    check(one.returncode == 0, f"fit-model exits 0 {one.stderr[-300:]}")
    two = run(tool, w("cloud.ply"), "--out", w("fit2.ply"), "--landmarks", w("fit2.json"), "--threads", "2",
              "--summary", w("summary.json"))
    check(two.returncode == 0, f"fit-model exits 0 at 2 threads {two.stderr[-300:]}")
    check(open(w("fit1.ply"), "rb").read() == open(w("fit2.ply"), "rb").read(), "the same fit bytes at 1 and 2 threads")

    header = ply_vertex_properties(w("fit2.ply"))
    for prop in ("property int label", "property uint curves", "property uchar support"):
        check(prop in header, f"fit.ply has {prop}")
    accuracy = run(surface_data, "accuracy", w("fit2.ply"), "--truth", w("truth.ply"), "--cloud", w("cloud.ply"))
    check(accuracy.returncode == 0, f"surface_data accuracy ran {accuracy.stderr}")
    if accuracy.returncode == 0:
        a = json.loads(accuracy.stdout)
        check(a["closed_manifold"], "the fit is a closed 2-manifold")
        check(a["mesh_to_truth"]["mean_mm"] <= 1.0, f"fit to truth mean {a['mesh_to_truth']['mean_mm']:.3f} mm <= 1.0")
        check(a["mesh_to_truth"]["p99_mm"] <= 3.0, f"fit to truth p99 {a['mesh_to_truth']['p99_mm']:.3f} mm <= 3.0")
    fit = json.load(open(w("fit2.json")))
    check(fit["format_name"] == "polescan-fit", "fit.json names its format")
    check(len(fit["regions"]) == 15 and all(r["vertices"] > 0 for r in fit["regions"]), "15 regions with vertices")
    check(all(r["supported"] > 0.4 * r["vertices"] for r in fit["regions"]), "every region mostly held by data")
    for name in ("crotch", "axilla_left", "acromion_right", "vertex"):
        check(name in fit["landmarks_mm"], f"landmark {name} in fit.json")
    summary = json.load(open(w("summary.json")))
    check(abs(summary["figures"]["stature_mm"] - fit["stature_mm"]) < 1e-9, "the summary's figures are fit.json's")

    # polescan-measure on the fit: every measurement for a woman, girths mostly on the scan, CSV alike.
    m = run(measure, w("fit2.ply"), "--scan", w("cloud.ply"), "--out", w("m.json"), "--csv", w("m.csv"), "--sex", "female",
            "--landmarks", w("fit2.json"))
    check(m.returncode == 0, f"measure exits 0 {m.stderr[-300:]}")
    if m.returncode == 0:
        rows = json.load(open(w("m.json")))["measurements"]
        keys = [r["measurement"] for r in rows]
        check(len(keys) == 17 and "under_bust_girth" in keys, f"17 measurements for a woman ({len(keys)})")
        girths = [r for r in rows if r["measurement"].endswith("_girth")]
        check(all(r["source"] in ("scan", "scan+fit") for r in girths), "every girth taken on the scan")
        check(all(r["scan_fraction"] > 0.5 for r in girths if r["measurement"] != "wrist_girth"),
              "girths run mostly over scan points")
        csv = open(w("m.csv")).read().splitlines()
        check(csv[0] == "measurement,value_mm,source,scan_fraction" and len(csv) == 18, "the CSV holds the same rows")
        check(all(abs(float(line.split(",")[1]) - r["value_mm"]) < 0.006 for line, r in zip(csv[1:], rows)),
              "the CSV's values are the JSON's")
    man = run(measure, w("fit2.ply"), "--scan", w("cloud.ply"), "--out", w("m2.json"), "--landmarks", w("fit2.json"))
    check(man.returncode == 0 and "under_bust_girth" not in open(w("m2.json")).read(), "no under-bust girth for a man")
    with open(w("lonely.ply"), "wb") as f:
        f.write(open(w("fit2.ply"), "rb").read())
    check_refused(run(measure, w("lonely.ply"), "--scan", w("cloud.ply"), "--out", w("m3.json")), w("m3.json"),
                  "lonely.json", "no landmarks beside the fit")
    check_refused(run(measure, w("cloud.ply"), "--scan", w("cloud.ply"), "--out", w("m4.json"), "--landmarks",
                      w("fit2.json")), w("m4.json"), "label", "a cloud given as the fit")

    # Poses a booth sees: arms 25 and 45 degrees from the body, feet apart, a turn about the vertical.
    for name, sex, pose in (("arms25-legs15-yaw12", "male", ["--arms", "25", "--legs", "15", "--yaw", "12"]),
                            ("arms45-yaw-10", "female", ["--arms", "45", "--yaw", "-10"])):
        made = run(surface_data, "cloud", "--body", sex, "--points", "500000", "--seed", "5", *pose,
                   "--out", w(name + ".ply"), "--truth", w(name + "-truth.ply"))
        check(made.returncode == 0, f"surface_data made the {name} cloud {made.stderr}")
        posed = run(tool, w(name + ".ply"), "--out", w(name + "-fit.ply"), "--landmarks", w(name + "-fit.json"))
        check(posed.returncode == 0, f"fit-model fits the {name} pose {posed.stderr[-300:]}")
        if posed.returncode != 0:
            continue
        a = json.loads(run(surface_data, "accuracy", w(name + "-fit.ply"), "--truth", w(name + "-truth.ply"),
                           "--cloud", w(name + ".ply")).stdout)
        print(f"{name}: fit to truth mean {a['mesh_to_truth']['mean_mm']:.3f} mm, p99 {a['mesh_to_truth']['p99_mm']:.3f} mm")
        check(a["closed_manifold"], f"{name}: the fit is a closed 2-manifold")
        check(a["mesh_to_truth"]["mean_mm"] <= 1.0, f"{name}: fit to truth mean <= 1.0 mm")
        check(a["mesh_to_truth"]["p99_mm"] <= 3.0, f"{name}: fit to truth p99 <= 3.0 mm")
        forward = json.load(open(w(name + "-fit.json")))["forward"]
        yaw = float(pose[pose.index("--yaw") + 1])
        check(abs(math.degrees(math.atan2(forward[1], forward[0])) - yaw) < 5, f"{name}: facing found within 5 degrees")

    # Bad input.
    cloud_header, records = read_cloud(w("cloud.ply"))
    z_of = lambda r: struct.unpack_from("<f", r, 8)[0]
    write_cloud(w("empty.ply"), cloud_header, [])
    check_refused(run(tool, w("empty.ply"), "--out", w("o1.ply")), w("o1.ply"), "no points", "an empty cloud")
    write_cloud(w("knees.ply"), cloud_header, [r for r in records if z_of(r) > 500])
    check_refused(run(tool, w("knees.ply"), "--out", w("o2.ply")), w("o2.ply"), "misses the feet", "cut off at the knees")
    shifted = []
    for r in records:
        x, y, z = struct.unpack_from("<fff", r, 0)
        shifted.append(struct.pack("<fff", x, y + 700.0, z) + r[12:])
    write_cloud(w("two.ply"), cloud_header, records + shifted)
    check_refused(run(tool, w("two.ply"), "--out", w("o3.ply")), w("o3.ply"), "more than one person", "two people")
    made = run(surface_data, "cloud", "--ellipsoid", "150", "150", "850", "--points", "50000", "--out", w("egg.ply"))
    egg_header, egg = read_cloud(w("egg.ply"))
    lifted = [struct.pack("<fff", *(v + (850.0 if i == 2 else 0.0) for i, v in enumerate(struct.unpack_from("<fff", r, 0))))
              + r[12:] for r in egg]
    write_cloud(w("column.ply"), egg_header, lifted)
    check_refused(run(tool, w("column.ply"), "--out", w("o4.ply")), w("o4.ply"), "not a person", "a column (the cylinder)")
    bare = [l for l in cloud_header if not l.startswith(("property float n"))]
    write_cloud(w("bare.ply"), bare, [r[:12] + r[24:] for r in records])
    check_refused(run(tool, w("bare.ply"), "--out", w("o5.ply")), w("o5.ply"), "no normals", "a cloud without normals")
    check_refused(run(tool, w("cloud.ply"), "--out", w("o6.ply"), "--template", w("no-such.ply")), w("o6.ply"),
                  "no-such.ply", "a missing template")
finish()
