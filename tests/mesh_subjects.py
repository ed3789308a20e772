#!/usr/bin/python3
"""A user's own body mesh through polescan-acquire and polescan-plan: a mesh in
the wrong units is refused at once, in bounded memory, naming the units; a
mesh facing another way than --mesh-front says is warned about; a subject
taller than the rig sees is warned about with the height lost; and plan's
figures never read wrong (zones are found on any body, and where they cannot
be they read unknown, not 0%; no share above 100%, also with every
rangefinder in one time slot)."""
import json
import os
import re
import resource
import subprocess
import sys
import tempfile

import numpy as np

from checks import check, finish

acquire, plan, body, rigs = sys.argv[1:5]
paper_rig = os.path.join(rigs, "yamauchi2007.json")

VERTEX = np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("label", "<i4")])


def read_body(path):
    """polescan-body's PLY: float64 x y z, int label, then the faces' bytes as they are."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode()
    vertices = int(re.search(r"element vertex (\d+)", header).group(1))
    faces = int(re.search(r"element face (\d+)", header).group(1))
    body_bytes = vertices * VERTEX.itemsize
    return np.frombuffer(data[end:end + body_bytes], VERTEX).copy(), faces, data[end + body_bytes:]


def write_body(path, vertices, faces, face_bytes):
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {len(vertices)}\nproperty double x\nproperty double y\nproperty double z\n"
              "property int label\n"
              f"element face {faces}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    with open(path, "wb") as f:
        f.write(header + vertices.tobytes() + face_bytes)


def limited(megabytes):
    """A child's address space bounded: a tool that sizes its work by a wrong-unit mesh dies instead of the machine."""
    def apply():
        resource.setrlimit(resource.RLIMIT_AS, (megabytes << 20, megabytes << 20))
    return apply


def run(*args, memory_mb=None):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=120,
                          preexec_fn=limited(memory_mb) if memory_mb else None)


def warnings(result):
    return [line for line in result.stderr.splitlines() if ": warning: " in line]


def percentages(text):
    return [float(p) for p in re.findall(r"(-?\d+(?:\.\d+)?)%", text)]


with tempfile.TemporaryDirectory() as work:
    median = os.path.join(work, "median.ply")
    r = run(body, "--median", "male", "--out", median)
    check(r.returncode == 0, "polescan-body writes the median man")
    vertices, faces, face_bytes = read_body(median)
    stature = vertices["z"].max() - vertices["z"].min()

    # Units: the same body in metres, and a body in millimetres told it is in metres.
    metres = os.path.join(work, "metres.ply")
    in_m = vertices.copy()
    for axis in "xyz":
        in_m[axis] /= 1000
    write_body(metres, in_m, faces, face_bytes)
    for tool, extra in ((acquire, ["--rig", paper_rig, "--out", os.path.join(work, "u.h5"), "--truth",
                                   os.path.join(work, "u-truth")]), (plan, [paper_rig])):
        name = os.path.basename(tool)
        for path, units, would in ((metres, "mm", "--mesh-units m"), (median, "m", "--mesh-units mm")):
            r = run(tool, *extra, "--mesh", path, "--mesh-units", units, memory_mb=2048)
            lines = [line for line in r.stderr.splitlines() if line.strip()]
            check(r.returncode == 2 and len(lines) == 1 and "--mesh-units" in lines[0] and f"in {units}" in lines[0]
                  and would in lines[0] and os.path.basename(path) in lines[0],
                  f"{name}: a mesh in the wrong units (--mesh-units {units}) is refused, naming the file, the units "
                  f"assumed and {would}, within 2 GB of address space: {lines}")
    check(not os.path.exists(os.path.join(work, "u.h5")), "polescan-acquire: nothing written for a refused mesh")
    # A lying mesh: refused when its height along the wrong axis is not a
    # person's (naming the axis that is), else warned about.
    r = run(plan, paper_rig, "--mesh", median, "--mesh-up", "+x", "--mesh-front", "+y")
    check(r.returncode == 2 and "--mesh-up +z or -z" in r.stderr, f"a mesh whose up axis is wrong: {r.stderr.strip()}")
    r = run(plan, paper_rig, "--mesh", median, "--mesh-up", "+y", "--coverage-only")
    check(r.returncode == 0 and any("is that the up axis?" in w for w in warnings(r)),
          f"... or, tall enough along it, warned about: {warnings(r)}")

    # Facing: the generator's body faces +X; turned to face -Y, the default --mesh-front is wrong.
    facing = os.path.join(work, "facing-y.ply")
    turned = vertices.copy()
    turned["x"], turned["y"] = vertices["y"], -vertices["x"]
    write_body(facing, turned, faces, face_bytes)
    r = run(plan, paper_rig, "--mesh", facing, "--coverage-only")
    check(r.returncode == 0 and any("--mesh-front -y" in w for w in warnings(r)),
          f"a mesh facing -Y with the default --mesh-front is warned about: {warnings(r)}")
    r = run(plan, paper_rig, "--mesh", facing, "--mesh-front", "-y", "--coverage-only")
    check(r.returncode == 0 and not any("--mesh-front" in w for w in warnings(r)),
          f"... and not with --mesh-front -y: {warnings(r)}")
    r = run(plan, paper_rig, "--mesh", median, "--coverage-only")
    check(r.returncode == 0 and not warnings(r), f"the median man as a mesh: no warning: {warnings(r)}")

    # A 2.2 m subject on the paper's rig (poles 2,135 mm): the head above the highest view is lost.
    tall = os.path.join(work, "tall.ply")
    scaled = vertices.copy()
    for axis in "xyz":
        scaled[axis] *= 2200 / stature
    write_body(tall, scaled, faces, face_bytes)
    tall_summary = os.path.join(work, "tall-summary.json")
    r = run(acquire, "--rig", paper_rig, "--mesh", tall, "--out", os.path.join(work, "tall.h5"), "--truth",
            os.path.join(work, "tall-truth"), "--summary", tall_summary)
    lost = [w for w in warnings(r) if "will be missing" in w]
    check(r.returncode == 0 and len(lost) == 1, f"polescan-acquire warns that a 2.2 m subject loses its top: {lost}")
    if r.returncode == 0:
        view = json.load(open(tall_summary))["figures"]["field_of_view"]
        seen, names, top = view["highest_seen_mm"], view["highest_views"], view["missing_top_mm"]
        check(view["in_view"] and abs(view["subject_top_mm"] - 2200) <= 1 and abs(2200 - seen - top) <= 1
              and 100 < top < 400, f"the height lost is the stature above the highest view: {top:.0f} mm")
        check(names and all(re.fullmatch(r"P\d-\d", n) for n in names), f"the highest rangefinders named: {names}")
        check(all(f"{n}" in lost[0] for n in names) and f"the top {top:.0f} mm" in lost[0],
              "the warning names them and the height lost")
    r = run(acquire, "--rig", paper_rig, "--mesh", median, "--out", os.path.join(work, "m.h5"), "--truth",
            os.path.join(work, "m-truth"))
    check(r.returncode == 0 and not warnings(r), f"a 1.75 m subject: no warning: {warnings(r)}")

    # Zones found on any body: the median man as a plain mesh gets zones close to the generator's own.
    r = run(plan, paper_rig, "--mesh", median, "--json", os.path.join(work, "plan.json"))
    check(all(0 <= p <= 100 for p in percentages(r.stdout)), "no share above 100% (the rig's own slots)")
    r = run(plan, paper_rig, "--subject", "median-male", "--json", os.path.join(work, "generated.json"))
    found = {row["region"]: row for row in json.load(open(os.path.join(work, "plan.json")))["bodies"][0]["coverage"]}
    own = {row["region"]: row for row in json.load(open(os.path.join(work, "generated.json")))["bodies"][0]["coverage"]}
    for region in ("chin (submental)", "armpits (axillary)", "groin"):
        f, g = found[region], own[region]
        check(f["area_mm2"] is not None and abs(f["area_mm2"] - g["area_mm2"]) <= 0.25 * g["area_mm2"]
              and abs(f["seen_by_1"] - g["seen_by_1"]) <= 0.05,
              f"{region} found on the mesh: {f['area_mm2'] and f['area_mm2'] / 100:.0f} cm^2, seen {f['seen_by_1']:.3f}; "
              f"the generator's {g['area_mm2'] / 100:.0f} cm^2, {g['seen_by_1']:.3f}")
    # A closed shape without arms or legs: its zones are unknown, never 0.
    blob = os.path.join(work, "blob.ply")
    rings, segments = 90, 60
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    points = [(0.0, 0.0, 1700.0)] + list(zip((180 * np.sin(t) * np.cos(p)).ravel(), (250 * np.sin(t) * np.sin(p)).ravel(),
                                          (850 + 850 * np.cos(t)).ravel())) + [(0.0, 0.0, 0.0)]
    triangles = []
    ring = lambda i, j: 1 + i * segments + j % segments
    for j in range(segments):
        triangles.append((0, ring(0, j), ring(0, j + 1)))
        triangles.append((len(points) - 1, ring(rings - 2, j + 1), ring(rings - 2, j)))
    for i in range(rings - 2):
        for j in range(segments):
            triangles += [(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)), (ring(i, j), ring(i + 1, j + 1), ring(i, j + 1))]
    shape = np.zeros(len(points), VERTEX)
    shape["x"], shape["y"], shape["z"] = np.array(points).T
    faces_dtype = np.dtype([("n", "u1"), ("i", "<i4", 3)])
    face_array = np.zeros(len(triangles), faces_dtype)
    face_array["n"], face_array["i"] = 3, triangles
    write_body(blob, shape, len(triangles), face_array.tobytes())
    r = run(plan, paper_rig, "--mesh", blob, "--coverage-only", "--json", os.path.join(work, "blob.json"))
    zone_lines = [line for line in r.stdout.splitlines() if re.match(r"\s+(chin|armpits|groin)", line)]
    check(r.returncode == 0 and len(zone_lines) == 3 and all("%" not in line and "unknown" in line for line in zone_lines),
          f"zones a shape without landmarks cannot have read unknown: {zone_lines} {r.stderr.strip()[-200:]}")
    zones = [row for row in json.load(open(os.path.join(work, "blob.json")))["bodies"][0]["coverage"]
             if row["region"] != "whole body"]
    check(all(row["seen_by_1"] is None for row in zones), "and null in plan's JSON")
    one_slot = json.load(open(paper_rig))
    one_slot["rig_id"] = "yamauchi2007-one-slot"
    one_slot["time_slots"] = 1
    for rf in one_slot["rangefinders"]:
        rf["time_slot"] = 0
    one_slot_path = os.path.join(work, "one-slot.json")
    json.dump(one_slot, open(one_slot_path, "w"))
    r = run(plan, one_slot_path, "--json", os.path.join(work, "one.json"))
    shares = percentages(r.stdout)
    check(r.returncode == 0 and shares and all(0 <= p <= 100 for p in shares),
          f"one time slot: every share within 0-100%: {max(shares) if shares else None}")
    own = [line for line in r.stdout.splitlines() if "the rig's own 1 slot" in line]
    check(len(own) == 1 and "lit by two projectors or more" in own[0], f"interference as a share of what can interfere: {own}")

finish()
