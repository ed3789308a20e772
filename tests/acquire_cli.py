#!/usr/bin/python3
"""polescan-acquire through its command line: byte-identical output for the
same arguments at any thread count, truth beside (never inside) the bundle,
a valid bundle, and a clear error (exit 2, nothing written) for bad input."""
import json
import math
import os
import subprocess
import sys
import tempfile

from checks import check, finish, sha

acquire, inspect, rigs = sys.argv[1], sys.argv[2], sys.argv[3]
tiny = os.path.join(rigs, "tiny2.json")


def ellipsoid_ply(path, a, b, c, z0, rings=24, sectors=48, drop_faces=0, scale=1.0):
    vertices = [(0, 0, z0 - c)]
    for i in range(1, rings):
        t = math.pi * i / rings
        for j in range(sectors):
            p = 2 * math.pi * j / sectors
            vertices.append((a * math.sin(t) * math.cos(p), b * math.sin(t) * math.sin(p), z0 - c * math.cos(t)))
    vertices.append((0, 0, z0 + c))
    top = len(vertices) - 1
    ring = lambda i, j: 1 + (i - 1) * sectors + (j % sectors)
    faces = [(0, ring(1, j + 1), ring(1, j)) for j in range(sectors)]
    for i in range(1, rings - 1):
        for j in range(sectors):
            faces.append((ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)))
            faces.append((ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)))
    faces += [(top, ring(rings - 1, j), ring(rings - 1, j + 1)) for j in range(sectors)]
    faces = faces[drop_faces:]
    with open(path, "w") as f:
        f.write(f"ply\nformat ascii 1.0\nelement vertex {len(vertices)}\nproperty float x\nproperty float y\n"
                f"property float z\nelement face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
        for v in vertices:
            f.write(" ".join(str(x * scale) for x in v) + "\n")
        for face in faces:
            f.write("3 " + " ".join(map(str, face)) + "\n")


def run(args):
    return subprocess.run([acquire] + args, capture_output=True, text=True)


with tempfile.TemporaryDirectory() as work:
    body = os.path.join(work, "blob.ply")
    ellipsoid_ply(body, 150, 200, 800, 850)

    # Same arguments, thread counts 1 and 2: identical bytes, bundle and truth.
    outputs = []
    for threads in ("1", "2"):
        out = os.path.join(work, f"run{threads}")
        os.makedirs(out)
        r = run(["--rig", tiny, "--mesh", body, "--seed", "3", "--subject-id", "blob", "--threads", threads,
                 "--out", os.path.join(out, "blob.h5"), "--truth", os.path.join(out, "truth")])
        check(r.returncode == 0, f"acquire --mesh with --threads {threads} succeeds" + ("" if r.returncode == 0 else ": " + r.stderr))
        outputs.append(out)
    names = ["blob.h5", "truth/truth.json", "truth/subject.ply", "truth/range_truth.h5"]
    for name in names:
        a, b = (os.path.join(o, name) for o in outputs)
        check(os.path.exists(a) and os.path.exists(b) and sha(a) == sha(b), f"{name} is byte-identical at 1 and 2 threads")
    bundle = os.path.join(outputs[0], "blob.h5")
    v = subprocess.run([inspect, "--validate", bundle], capture_output=True, text=True)
    check(v.returncode == 0, "the simulated bundle is valid")
    info = json.loads(subprocess.run([inspect, "--json", bundle], capture_output=True, text=True).stdout)
    check(info["subject_id"] == "blob" and info["rig_id"] == "tiny2" and len(info["rangefinders"]) == 2,
          "bundle records subject and rig")
    truth = json.load(open(os.path.join(outputs[0], "truth", "truth.json")))
    check(len(truth["rangefinders"]) == 2 and "world_from_camera" in truth["rangefinders"][0], "truth holds the true poses")
    # No truth inside the bundle: only the documented groups.
    dump = subprocess.run(["h5dump", "-n", bundle], capture_output=True, text=True).stdout
    check("depth" not in dump and "truth" not in dump, "the bundle holds no ground truth")

    # A sampled body: the generator, too, is reproducible.
    sampled = []
    for k in ("a", "b"):
        out = os.path.join(work, f"sample-{k}")
        os.makedirs(out)
        r = run(["--rig", tiny, "--sample", "3", "--seed", "9", "--out", os.path.join(out, "s.h5"),
                 "--truth", os.path.join(out, "truth"), "--threads", "1" if k == "a" else "2"])
        check(r.returncode == 0, f"acquire --sample ({k}) succeeds" + ("" if r.returncode == 0 else ": " + r.stderr))
        sampled.append(out)
    for name in ["s.h5", "truth/truth.json", "truth/subject.ply", "truth/range_truth.h5", "truth/measurements.json"]:
        a, b = (os.path.join(o, name) for o in sampled)
        check(os.path.exists(a) and sha(a) == sha(b), f"sampled body: {name} is byte-identical")

    # Another seed: another bundle (noise and sway).
    r = run(["--rig", tiny, "--mesh", body, "--seed", "4", "--subject-id", "blob",
             "--out", os.path.join(work, "seed4.h5"), "--truth", os.path.join(work, "truth4")])
    check(r.returncode == 0 and sha(os.path.join(work, "seed4.h5")) != sha(bundle), "another seed gives another capture")

    # Targets.
    for target in (["--cylinder"], ["--board", "A1:3"]):
        r = run(["--rig", tiny, "--out", os.path.join(work, "t.h5"), "--truth", os.path.join(work, "tt")] + target)
        ok = r.returncode == 0
        if ok:
            t = json.load(open(os.path.join(work, "tt", "truth.json")))
            ok = t["kind"] == "calibration-target" and len(t["subject"]["points"]) > 20
        check(ok, f"acquire {' '.join(target)} writes a calibration-target capture with its points" + ("" if ok else r.stderr))

    # Bad input: exit 2, one line naming the problem, nothing at the output path.
    open_mesh = os.path.join(work, "open.ply")
    ellipsoid_ply(open_mesh, 150, 200, 800, 850, drop_faces=5)
    small_mesh = os.path.join(work, "small.obj")
    with open(small_mesh, "w") as f:  # a closed tetrahedron 100 mm tall: not a person
        f.write("v 20000 20000 0\nv 20100 20000 0\nv 20000 20100 0\nv 20000 20000 100\n"
                "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n")
    empty_mesh = os.path.join(work, "empty.ply")
    with open(empty_mesh, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 0\nproperty list uchar int vertex_indices\nend_header\n")
    overlap_rig = os.path.join(work, "overlap.json")
    rig = json.load(open(tiny))
    rig["poles"][1]["position_mm"] = [1100.0, 50.0]
    json.dump(rig, open(overlap_rig, "w"))
    cases = [
        (["--rig", tiny, "--mesh", open_mesh], "open.ply", "not a closed surface"),
        (["--rig", tiny, "--mesh", empty_mesh], "empty.ply", "no vertices"),
        (["--rig", tiny, "--mesh", small_mesh], "small.obj", "a person is 0.5-2.5 m"),
        (["--rig", tiny, "--mesh", body, "--mesh-units", "furlong"], "--mesh-units", "furlong"),
        (["--rig", overlap_rig, "--mesh", body], "overlap.json", "overlaps pole"),
        (["--rig", tiny], "give a subject", "give a subject"),
    ]
    for args, where, what in cases:
        out = os.path.join(work, "bad.h5")
        r = run(args + ["--out", out, "--truth", os.path.join(work, "bad-truth")])
        message = r.stderr.strip()
        ok = (r.returncode == 2 and len(message.splitlines()) == 1 and where in message and what in message
              and not os.path.exists(out))
        check(ok, f"bad input {what!r}: exit 2, one line, nothing written" + ("" if ok else f" (got {r.returncode}: {message})"))

finish()
