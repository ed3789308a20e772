#!/usr/bin/python3
"""polescan-fuse through its command line, on the tiny2 rig with a
calibration written from the range bundle's nominal poses: a PLY cloud as
format/cloud.md says (read here with numpy), the same bytes at 1 and 2
threads, and bad input (a calibration of another rig, a missing file, an
unlit capture) giving one line naming the files (exit 2) with nothing
written."""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from checks import check, finish, one_line_error, sha
from nominal_calibration import calibration_from

fuse, decode, acquire, rigs = sys.argv[1:5]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True)


def read_cloud(path):
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode().strip()
            header.append(line)
            if line == "end_header":
                break
        dtype = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
                 ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("view", "u1"), ("quality", "<f4")]
        return header, np.frombuffer(f.read(), dtype=dtype)


with tempfile.TemporaryDirectory() as work:
    capture, truth, range_h5 = (os.path.join(work, n) for n in ("s.h5", "truth", "range.h5"))
    r = run(acquire, "--rig", os.path.join(rigs, "tiny2.json"), "--sample", "0", "--seed", "1", "--out", capture,
            "--truth", truth, "--subject-id", "S0")
    check(r.returncode == 0, "acquire a tiny capture")
    check(run(decode, capture, "--out", range_h5).returncode == 0, "decode it")
    calibration = os.path.join(work, "cal.json")
    calibration_from(range_h5, calibration)
    range_sha = sha(range_h5)

    outs = []
    for threads in ("1", "2"):
        out = os.path.join(work, f"cloud-{threads}.ply")
        r = run(fuse, range_h5, "--calibration", calibration, "--out", out, "--threads", threads, "--truth", truth)
        check(r.returncode == 0, f"fuse at {threads} thread(s) exits 0")
        outs.append(out)
    print(r.stdout)
    check(os.path.exists(outs[0]) and sha(outs[0]) == sha(outs[1]), "same bytes at 1 and 2 threads")
    check(sha(range_h5) == range_sha, "the range bundle is not modified")
    check("against the true surface" in r.stdout and "coverage" in r.stdout, "--truth prints the comparison")
    header, cloud = read_cloud(outs[0])
    check(header[1] == "format binary_little_endian 1.0" and any(h.startswith("comment polescan") for h in header),
          "binary little-endian PLY with its provenance comment")
    expected = [f"property {t} {n}" for t, n in (("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"),
                                                  ("float", "ny"), ("float", "nz"), ("uchar", "red"), ("uchar", "green"),
                                                  ("uchar", "blue"), ("uchar", "view"), ("float", "quality"))]
    check([h for h in header if h.startswith("property")] == expected, "the properties of format/cloud.md, in order")
    n = int([h for h in header if h.startswith("element vertex")][0].split()[2])
    check(n == len(cloud) and n > 50, f"{n} points, as the header says")
    normals = np.stack([cloud["nx"], cloud["ny"], cloud["nz"]], axis=1)
    check(np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-4), "unit normals")
    check(set(np.unique(cloud["view"])) <= {0, 1} and np.all((cloud["quality"] >= 0) & (cloud["quality"] <= 1)),
          "views are rangefinder indices, quality in [0, 1]")

    # Bad input: one line naming the files, exit 2, nothing written.
    bad = os.path.join(work, "bad.ply")
    other = os.path.join(work, "other.json")
    calibration_from(range_h5, other, rig_id="quad1280")
    r = run(fuse, range_h5, "--calibration", other, "--out", bad)
    check(one_line_error(r, "range.h5", "tiny2", "other.json", "quad1280") and not os.path.exists(bad),
          "a calibration of another rig names both rig ids; nothing written")
    r = run(fuse, range_h5, "--calibration", os.path.join(work, "missing.json"), "--out", bad)
    check(one_line_error(r, "missing.json") and not os.path.exists(bad), "missing calibration: one line, nothing written")
    r = run(fuse, os.path.join(work, "missing.h5"), "--calibration", calibration, "--out", bad)
    check(one_line_error(r, "missing.h5") and not os.path.exists(bad), "missing range bundle: one line, nothing written")
    dark = os.path.join(work, "dark.h5")
    shutil.copy(range_h5, dark)
    with h5py.File(dark, "r+") as f:
        for rid in f["rangefinders"].attrs["ids"]:
            g = f["rangefinders"][rid]
            g["mask"][...] = 2
            g["xyz_mm"][...] = np.nan
            g["projector_px"][...] = np.nan
            if "estimate" in g:  # format 1.1: no estimate, reason low contrast (1)
                g["estimate"][...] = 0
                g["reason"][...] = 1
            for name in ("valid_pixels", "impossible_code_pixels", "inconsistent_pixels", "interfered_pixels",
                         "saturated_pixels", "unreliable_bit_pixels"):
                g.attrs[name] = 0
            g.attrs["low_contrast_pixels"] = g["mask"].size
    r = run(fuse, dark, "--calibration", calibration, "--out", bad)
    check(one_line_error(r, "dark.h5", "no range point") and not os.path.exists(bad),
          "an unlit capture gives an error, not an empty cloud")

finish()
