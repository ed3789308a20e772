#!/usr/bin/python3
"""polescan-poisson-mesh through its command line: a closed 2-manifold binary
PLY with the same bytes at any thread count and its provenance (tool, version,
options, the cloud's sha256) in a comment; the trimmed mesh open at the holes;
--truth distances; the floor cut (on by default, --no-floor); bad input giving
one line naming the file (exit 2) and nothing written. The test ellipsoid lies
about the origin, so it is meshed with --no-floor except where the floor is
tested."""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from checks import check, check_refused, finish, read_ply_header, sha

tool, surface_data = sys.argv[1:3]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True)


def read_ply(path):
    """Header lines, vertices (#V x 3) and faces (#F x 3) of polescan's binary mesh PLY."""
    with open(path, "rb") as f:
        header = read_ply_header(f)
        counts = {l.split()[1]: int(l.split()[2]) for l in header if l.startswith("element")}
        labels = any(l == "property int label" for l in header)
        vertex_type = np.dtype([("xyz", "<f8", 3)] + ([("label", "<i4")] if labels else []))
        vertices = np.frombuffer(f.read(vertex_type.itemsize * counts["vertex"]), vertex_type)["xyz"]
        faces = np.frombuffer(f.read(13 * counts["face"]), np.dtype([("n", "u1"), ("v", "<i4", 3)]))
        return header, vertices, faces


def closed_manifold(faces):
    """Every directed edge once, and its reverse once."""
    v = faces["v"]
    if not np.all(faces["n"] == 3):
        return False
    directed = np.concatenate([v[:, [0, 1]], v[:, [1, 2]], v[:, [2, 0]]])
    keys = directed[:, 0].astype(np.int64) * (1 << 32) + directed[:, 1]
    reverse = directed[:, 1].astype(np.int64) * (1 << 32) + directed[:, 0]
    return len(np.unique(keys)) == len(keys) and np.array_equal(np.sort(keys), np.sort(reverse))


with tempfile.TemporaryDirectory() as work:
    cloud, truth = os.path.join(work, "cloud.ply"), os.path.join(work, "truth.ply")
    r = run(surface_data, "cloud", "--ellipsoid", "90", "70", "50", "--points", "20000", "--seed", "3",
            "--out", cloud, "--truth", truth)
    check(r.returncode == 0, "sample an ellipsoid cloud")
    cloud_sha = sha(cloud)

    outs = []
    for threads in ("1", "2"):
        out = os.path.join(work, f"mesh-{threads}.ply")
        summary = os.path.join(work, f"summary-{threads}.json")
        r = run(tool, cloud, "--out", out, "--depth", "6", "--threads", threads, "--no-floor", "--summary", summary)
        check(r.returncode == 0, f"mesh at {threads} thread(s) exits 0: {r.stderr.strip()}")
        outs.append(out)
    check(sha(outs[0]) == sha(outs[1]), "same bytes at 1 and 2 threads")
    check(sha(cloud) == cloud_sha, "the cloud is not modified")
    check("closed 2-manifold" in r.stdout, "the printed summary says closed")
    figures = json.load(open(summary))["figures"]
    check(figures["components"] == 1, f"one component ({figures['components']})")
    header, vertices, faces = read_ply(outs[0])
    check(header[1] == "format binary_little_endian 1.0", "binary little-endian PLY")
    check(len(faces) > 1000 and closed_manifold(faces), f"closed 2-manifold ({len(faces)} faces)")
    radius = np.sqrt((vertices[:, 0] / 90) ** 2 + (vertices[:, 1] / 70) ** 2 + (vertices[:, 2] / 50) ** 2)
    check(np.all(np.abs(radius - 1) < 0.02), "every vertex lies on the ellipsoid (within 2 % of its semi-axes)")
    comments = [l for l in header if l.startswith("comment provenance ")]
    check(len(comments) == 1, "one provenance comment")
    if comments:
        provenance = json.loads(comments[0][len("comment provenance "):])
        check(provenance["tool"] == "polescan-poisson-mesh" and provenance["version"], "provenance names tool and version")
        check(provenance["options"]["depth"] == 6 and "point_weight" in provenance["options"], "provenance has the options")
        check(provenance["inputs"][0]["sha256"] == cloud_sha, "provenance has the cloud's sha256")
        check("threads" not in provenance["options"], "the thread count is not an option")
        check(provenance["options"]["cut_at_floor"] is False and provenance["options"]["floor_z_mm"] == 0,
              "provenance has the floor options")

    # The floor (z = 0 by default) cuts the ellipsoid in half and closes it with a flat cap on the floor.
    floored = os.path.join(work, "floored.ply")
    summary = os.path.join(work, "floored-summary.json")
    r = run(tool, cloud, "--out", floored, "--depth", "6", "--summary", summary)
    check(r.returncode == 0, f"mesh with the floor exits 0: {r.stderr.strip()}")
    check("cut there, closed by a flat cap" in r.stdout, f"the printed summary reports the cut: {r.stdout.strip()}")
    figures = json.load(open(summary))["figures"]
    check(figures["floor_cut"] and figures["floor_contact_mm2"] > 0 and figures["lowest_z_mm"] == 0.0,
          f"the cut and its cap in the summary: {figures['floor_contact_mm2']} mm^2")
    _, vertices, faces = read_ply(floored)
    check(closed_manifold(faces), "the cut mesh is closed")
    check(vertices[:, 2].min() == 0.0, f"the lowest vertex lies on the floor ({vertices[:, 2].min()})")
    above = vertices[vertices[:, 2] > 3]
    radius = np.sqrt((above[:, 0] / 90) ** 2 + (above[:, 1] / 70) ** 2 + (above[:, 2] / 50) ** 2)
    check(np.all(np.abs(radius - 1) < 0.02), "above the floor every vertex lies on the ellipsoid")
    summary = os.path.join(work, "raised-summary.json")
    r = run(tool, cloud, "--out", os.path.join(work, "raised.ply"), "--depth", "6", "--floor-z-mm", "-60",
            "--summary", summary)
    check(r.returncode == 0 and "not reached, no cut" in r.stdout, f"a floor below the surface cuts nothing: {r.stdout}")
    check(not json.load(open(summary))["figures"]["floor_cut"], "no cut in the summary")
    help_text = run(tool, "--help").stdout
    check("--no-floor" in help_text and "--floor-z-mm FLOAT=0" in help_text, "--help shows the floor options and default")

    # A cloud with a hole (one cap of the ellipsoid cut away): the mesh stays closed, the trimmed one is open.
    holed = os.path.join(work, "holed.ply")
    with open(cloud, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    head = data[:end].decode()
    count = int([l for l in head.splitlines() if l.startswith("element vertex")][0].split()[2])
    stride = (len(data) - end) // count
    points = np.frombuffer(data[end:], np.uint8).reshape(count, stride)
    z = points[:, 8:12].copy().view("<f4")[:, 0]
    kept = points[z < 35]
    with open(holed, "wb") as f:
        f.write(head.replace(f"element vertex {count}", f"element vertex {len(kept)}").encode())
        f.write(kept.tobytes())
    out, trimmed = os.path.join(work, "holed-mesh.ply"), os.path.join(work, "holed-trimmed.ply")
    summary = os.path.join(work, "holed-summary.json")
    r = run(tool, holed, "--out", out, "--trimmed", trimmed, "--depth", "6", "--truth", truth, "--captured-mm", "5",
            "--no-floor", "--summary", summary)
    check(r.returncode == 0, f"a cloud with a hole meshes: {r.stderr.strip()}")
    _, _, faces = read_ply(out)
    check(closed_manifold(faces), "the mesh over the hole is closed")
    _, trimmed_vertices, trimmed_faces = read_ply(trimmed)
    check(not closed_manifold(trimmed_faces) and len(trimmed_faces) < len(faces), "the trimmed mesh is open and smaller")
    check(np.all(trimmed_vertices[:, 2] < 35 + 10), "the trimmed mesh leaves the hole out")
    figures = json.load(open(summary))["figures"]
    check(figures["bridged_area_fraction"] > 0.01, f"the bridged area is reported: {figures['bridged_area_fraction']}")
    check("mesh -> truth: mean" in r.stdout and "truth -> mesh: mean" in r.stdout, "--truth prints both ways")
    check(figures["truth"]["mesh_to_truth"]["count"] > 0 and figures["truth"]["truth_to_mesh"]["count"] > 0,
          "--truth measures both ways")

    # Bad input: one line naming the file, exit 2, nothing written.
    def refused(args, needle, what):
        target = os.path.join(work, "never.ply")
        check_refused(run(tool, *args, "--out", target), target, needle, what)

    empty = os.path.join(work, "empty.ply")
    with open(empty, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                "property float nx\nproperty float ny\nproperty float nz\nend_header\n")
    bare = os.path.join(work, "bare.ply")
    with open(bare, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "end_header\n0 0 0\n1 0 0\n0 1 0\n")
    refused([os.path.join(work, "missing.ply")], "missing.ply", "missing cloud")
    refused([empty], "empty.ply", "empty cloud")
    refused([bare], "normals", "cloud without normals")
    refused([cloud, "--depth", "20"], "depth", "bad depth")
    refused([cloud, "--floor-z-mm", "nan"], "floor_z_mm", "a floor that is not a number")
    refused([cloud, "--truth", os.path.join(work, "no-truth.ply")], "no-truth.ply", "missing truth")

finish()
