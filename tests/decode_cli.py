#!/usr/bin/python3
"""polescan-decode through its command line: a valid range bundle with the
same bytes at any thread count, an all-dark stack giving an empty masked
range image with a warning (never invented points), and bad input giving one
line naming the file (exit 2) and nothing written."""
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from checks import as_str, check, check_refused, finish, sha

decode, acquire, inspect, rigs, fixtures = sys.argv[1:6]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True)


with tempfile.TemporaryDirectory() as work:
    capture = os.path.join(work, "s.h5")
    truth = os.path.join(work, "truth")
    r = run(acquire, "--rig", os.path.join(rigs, "tiny2.json"), "--sample", "0", "--seed", "1", "--out", capture,
            "--truth", truth, "--subject-id", "S0")
    check(r.returncode == 0, "acquire a tiny capture")
    capture_sha = sha(capture)

    # Decode twice at different thread counts: same bytes; valid range bundle; the capture untouched.
    outs = []
    for threads in ("1", "2"):
        out = os.path.join(work, f"range-{threads}.h5")
        r = run(decode, capture, "--out", out, "--threads", threads, "--truth", truth)
        check(r.returncode == 0, f"decode at {threads} thread(s) exits 0")
        outs.append(out)
    check(sha(outs[0]) == sha(outs[1]), "same bytes at 1 and 2 threads")
    check(sha(capture) == capture_sha, "the capture bundle is not modified")
    r = run(inspect, outs[0], "--validate")
    check(r.returncode == 0, "the range bundle validates")
    check("error against the truth" in run(decode, capture, "--out", outs[0], "--truth", truth).stdout,
          "--truth prints the error table")
    with h5py.File(outs[0], "r") as f:
        check(as_str(f.attrs["source_capture_sha256"]) == capture_sha, "the range bundle records the capture's sha256")
        for rid in map(as_str, f["rangefinders"].attrs["ids"]):
            g = f["rangefinders"][rid]
            mask = g["mask"][...]
            xyz = g["xyz_mm"][...]
            check(np.all(np.isfinite(xyz[mask == 1])) and np.all(np.isnan(xyz[mask != 1])),
                  f"{rid}: points exactly where the mask says valid")
            check((mask == 1).sum() > 100, f"{rid}: has points")

    # Two coded axes, 16-bit samples (OpenCV's order): decodes.
    r = run(decode, os.path.join(fixtures, "valid", "tiny2-uint16-opencv-uv.h5"), "--out", os.path.join(work, "uv.h5"))
    check(r.returncode == 0, "two-axis uint16 fixture decodes")

    # An all-dark stack: every frame of one rangefinder black. Empty range image, a warning, exit 0.
    dark = os.path.join(work, "dark.h5")
    shutil.copy(capture, dark)
    with h5py.File(dark, "r+") as f:
        first = as_str(f["rangefinders"].attrs["ids"][0])
        frames = f["rangefinders"][first]["frames"]
        frames[...] = np.zeros(frames.shape, frames.dtype)
    out = os.path.join(work, "dark-range.h5")
    r = run(decode, dark, "--out", out)
    check(r.returncode == 0, "an all-dark stack still decodes the capture")
    check(first in r.stderr and "no valid pixel" in r.stderr, f"a warning names the dark rangefinder {first}")
    with h5py.File(out, "r") as f:
        mask = f["rangefinders"][first]["mask"][...]
        check(np.all(mask != 1) and np.all(mask & 2), "the dark rangefinder has no point, every pixel low contrast")

    # A calibration that does not fit the codes (the projector put below the
    # camera instead of above): a warning naming the rangefinder, no points invented.
    wrong = os.path.join(work, "wrong-calibration.h5")
    shutil.copy(capture, wrong)
    with h5py.File(wrong, "r+") as f:
        first = as_str(f["rangefinders"].attrs["ids"][0])
        transform = f["rangefinders"][first]["projector"]["camera_from_projector"]
        m = transform[...]
        m[:3, 3] = -m[:3, 3]
        transform[...] = m
    out = os.path.join(work, "wrong-range.h5")
    r = run(decode, wrong, "--out", out)
    check(r.returncode == 0, "a capture with a wrong calibration still decodes")
    check(first in r.stderr and "does not fit the codes" in r.stderr,
          f"a warning says the calibration of {first} does not fit: {r.stderr.strip()}")
    with h5py.File(out, "r") as f:
        mask = f["rangefinders"][first]["mask"][...]
        check((mask == 1).sum() < (mask != 1).sum() // 10, "few or no points where the calibration does not fit")

    # Bad input: one line naming the file, exit 2, nothing written.
    def refused(args, needle, what):
        target = os.path.join(work, "never.h5")
        check_refused(run(decode, *args, "--out", target), target, needle, what)

    refused([os.path.join(work, "missing.h5")], "missing.h5", "missing capture")
    refused([os.path.join(fixtures, "invalid", "missing-frames.h5")], "missing-frames.h5", "capture without frames")
    refused([os.path.join(fixtures, "invalid", "checksum-failure.h5")], "checksum-failure.h5", "corrupt frame")
    refused([os.path.join(fixtures, "invalid", "frame-count-mismatch.h5")], "frame-count-mismatch.h5",
            "stack that does not match its sequence")
    refused([capture, "--window-px", "0"], "window_px", "bad option")
    refused([capture, "--truth", os.path.join(work, "no-truth")], "no-truth", "missing truth folder")

finish()
