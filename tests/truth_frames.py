#!/usr/bin/python3
"""A body mesh from outside polescan (MakeHuman, ../shared/data/makehuman;
skipped when absent) through acquire, decode, calibrate, fuse and
poisson-mesh with `--truth DIR` everywhere and no hand step: the figures fuse
and poisson-mesh report against the truth folder (their --summary files) match an independent
computation here (numpy, point to triangle) against the true surface posed
by truth.json at the reference slot the cloud records, and not the surface
at rest. The truth folder's subject_posed.ply is that posed surface."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from checks import check, finish

acquire, decode, calibrate, fuse, poisson, rigs, targets, data = sys.argv[1:9]
candidates = [os.path.join(d, "makehuman", "female-heavy.ply") for d in (data, "/work/shared/data")]
mesh_path = next((p for p in candidates if os.path.exists(p)), candidates[0])
if not os.path.exists(mesh_path):
    print(f"skipped: {mesh_path} is absent")
    sys.exit(77)
rig = os.path.join(rigs, "yamauchi2007.json")


def run(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600)
    check(r.returncode == 0, f"{os.path.basename(str(args[0]))} exits 0 {r.stderr.strip()[-300:]}")
    return r.stdout


def read_ply(path):
    """A binary little-endian PLY's vertices (x y z as float or double, any other scalar properties) and triangles."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode(errors="replace").splitlines()
    sizes = {"float": "<f4", "double": "<f8", "int": "<i4", "uchar": "u1", "uint": "<u4", "char": "i1"}
    elements, current, comments = [], None, []
    for line in header:
        words = line.split()
        if words[:1] == ["comment"]:
            comments.append(line[8:])
        elif words[:1] == ["element"]:
            current = [words[1], int(words[2]), []]
            elements.append(current)
        elif words[:1] == ["property"] and words[1] != "list":
            current[2].append((words[2], sizes[words[1]]))
    offset, vertices, faces = end, None, None
    for name, count, properties in elements:
        if name == "vertex":
            dtype = np.dtype(properties)
            v = np.frombuffer(data[offset:offset + count * dtype.itemsize], dtype)
            vertices = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float64)
            offset += count * dtype.itemsize
        elif name == "face":
            f = np.frombuffer(data[offset:offset + count * 13], np.dtype([("n", "u1"), ("i", "<i4", 3)]))
            faces = f["i"].astype(np.int64)
            offset += count * 13
    return vertices, faces, comments


def point_triangle_distances(points, a, b, c):
    """Distance from each point to the nearest of the triangles (a, b, c): the closest point by region (Ericson)."""
    best = np.full(len(points), np.inf)
    ab, ac = b - a, c - a
    for start in range(0, len(points), 16):
        p = points[start:start + 16, None, :]
        ap, bp, cp = p - a, p - b, p - c
        d1, d2 = np.einsum("ij,kij->ki", ab, ap), np.einsum("ij,kij->ki", ac, ap)
        d3, d4 = np.einsum("ij,kij->ki", ab, bp), np.einsum("ij,kij->ki", ac, bp)
        d5, d6 = np.einsum("ij,kij->ki", ab, cp), np.einsum("ij,kij->ki", ac, cp)
        va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
        with np.errstate(divide="ignore", invalid="ignore"):
            denom = va + vb + vc
            v, w = vb / denom, vc / denom
            q = a + ab * v[..., None] + ac * w[..., None]  # inside the face
            # Edges, then vertices, override where the point's region is theirs.
            t = d1 / (d1 - d3)
            q = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[..., None], a + ab * t[..., None], q)
            t = d2 / (d2 - d6)
            q = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[..., None], a + ac * t[..., None], q)
            t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            q = np.where(((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[..., None], b + (c - b) * t[..., None], q)
        q = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, q)
        q = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, q)
        q = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, q)
        best[start:start + 16] = np.linalg.norm(q - p, axis=2).min(axis=1)
    return best


def posed(truth_dir, slot):
    vertices, faces, _ = read_ply(os.path.join(truth_dir, "subject.ply"))
    truth = json.load(open(os.path.join(truth_dir, "truth.json")))
    pose = np.array([s for s in truth["sway"]["slots"] if s["slot"] == slot][0]["poses"][0]["world_from_subject"])
    return vertices @ pose[:3, :3].T + pose[:3, 3], faces


def recorded_slot(path):
    for comment in read_ply(path)[2]:
        for prefix in ("polescan ", "provenance "):
            if comment.startswith(prefix):
                return json.loads(comment[len(prefix):]).get("frame", {}).get("reference_slot")
    return None


with tempfile.TemporaryDirectory() as work:
    w = lambda name: os.path.join(work, name)
    run(acquire, "--rig", rig, "--mesh", mesh_path, "--mesh-front", "-y", "--session-id", "s1", "--subject-id", "mh",
        "--out", w("mh.h5"), "--truth", w("truth"))
    run(acquire, "--rig", rig, "--cylinder", "--session-id", "s1", "--subject-id", "cylinder", "--out", w("cyl.h5"),
        "--truth", w("cyl-truth"))
    run(decode, w("mh.h5"), "--out", w("mh-range.h5"))
    run(decode, w("cyl.h5"), "--out", w("cyl-range.h5"))
    run(calibrate, w("cyl-range.h5"), "--target", os.path.join(targets, "yamauchi2007-cylinder.json"), "--out",
        w("cal.json"))
    run(fuse, w("mh-range.h5"), "--calibration", w("cal.json"), "--out", w("cloud.ply"), "--truth", w("truth"),
        "--summary", w("fuse-summary.json"))
    meshed = run(poisson, w("cloud.ply"), "--out", w("mesh.ply"), "--depth", "9", "--truth", w("truth"),
                 "--summary", w("poisson-summary.json"))
    fused_figures = json.load(open(w("fuse-summary.json")))["figures"]
    meshed_figures = json.load(open(w("poisson-summary.json")))["figures"]

    slot = recorded_slot(w("cloud.ply"))
    check(slot is not None and recorded_slot(w("mesh.ply")) == slot, f"cloud and mesh record the reference slot: {slot}")
    truth_vertices, truth_faces = posed(w("truth"), slot)
    posed_file, posed_faces, posed_comments = read_ply(w("truth/subject_posed.ply"))
    check(np.array_equal(posed_faces, truth_faces) and np.abs(posed_file - truth_vertices).max() < 1e-6
          and any(f"time slot {slot}'s pose" in c for c in posed_comments),
          "the truth folder's subject_posed.ply is subject.ply at that slot's pose")
    a, b, c = (truth_vertices[truth_faces[:, k]] for k in range(3))
    rest_vertices, _, _ = read_ply(os.path.join(w("truth"), "subject.ply"))
    ra, rb, rc = (rest_vertices[truth_faces[:, k]] for k in range(3))
    rng = np.random.default_rng(1)

    # The cloud: mean distance of every point to the truth, capped at 50 mm.
    printed = fused_figures["truth"]["mean_mm"]
    cloud, _, _ = read_ply(w("cloud.ply"))
    sample = cloud[rng.choice(len(cloud), 2000, replace=False)]
    mean = np.minimum(point_triangle_distances(sample, a, b, c), 50).mean()
    at_rest = np.minimum(point_triangle_distances(sample, ra, rb, rc), 50).mean()
    print(f"  cloud to truth: polescan-fuse {printed:.3f} mm, here {mean:.3f} mm (2,000 points); at rest {at_rest:.3f} mm")
    check(abs(mean - printed) <= 0.1 * printed + 0.01, "polescan-fuse's mean to the truth folder matches (10%)")
    check(at_rest > 3 * printed, "the surface at rest would read far worse (the check can fail)")

    # The mesh: mean distance of its vertices in the captured area (within 3 mm of a cloud point).
    printed = meshed_figures["truth"]["mesh_to_truth"]["mean_mm"]
    check(f"at slot {slot}'s pose" in meshed, "poisson-mesh names the slot the truth is posed at")
    vertices, _, _ = read_ply(w("mesh.ply"))
    cells = {}
    for index, key in enumerate(map(tuple, np.floor(cloud / 3).astype(np.int64))):
        cells.setdefault(key, []).append(index)
    candidates = vertices[rng.choice(len(vertices), 20000, replace=False)]
    captured = []
    offsets = [np.array([i, j, k]) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)]
    for v in candidates:
        key = np.floor(v / 3).astype(np.int64)
        near = [i for o in offsets for i in cells.get(tuple(key + o), [])]
        if near and np.linalg.norm(cloud[near] - v, axis=1).min() <= 3:
            captured.append(v)
        if len(captured) == 2000:
            break
    captured = np.array(captured)
    mean = np.minimum(point_triangle_distances(captured, a, b, c), 50).mean()
    at_rest = np.minimum(point_triangle_distances(captured, ra, rb, rc), 50).mean()
    print(f"  mesh to truth: polescan-poisson-mesh {printed:.3f} mm, here {mean:.3f} mm (2,000 vertices near the "
          f"cloud); at rest {at_rest:.3f} mm")
    check(abs(mean - printed) <= 0.15 * printed + 0.02, "polescan-poisson-mesh's mean to the truth folder matches (15%)")
    check(at_rest > 3 * printed, "the surface at rest would read far worse")

finish()
