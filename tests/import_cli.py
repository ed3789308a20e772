#!/usr/bin/python3
"""polescan-import through its command line: a valid bundle with the same
bytes at any thread count, and for bad input exit 2 with one line naming the
file and field, and nothing written."""
import os
import shutil
import subprocess
import sys
import tempfile

from checks import check, finish, sha
from import_inputs import write_calibration, write_capture, write_png

importer, inspect = sys.argv[1], sys.argv[2]
def run(args):
    return subprocess.run([importer] + args, capture_output=True, text=True)


with tempfile.TemporaryDirectory() as work:
    images = os.path.join(work, "capture")
    write_capture(images)
    seq = os.path.join(work, "seq.json")
    with open(seq, "w") as f:
        f.write('{"preset": "opencv-graycode", "projector_width": 1024, "projector_height": 768}\n')
    cal = os.path.join(work, "cal.xml")
    write_calibration(cal)
    common = ["--sequence", seq, "--calibration", cal, "--created-utc", "2026-02-03T04:05:06Z"]

    # A valid bundle, the same bytes at 1 and 2 threads.
    outputs = []
    for threads in ("1", "2"):
        folder = os.path.join(work, f"run{threads}")
        os.makedirs(folder)
        out = os.path.join(folder, "board.h5")
        r = run([images, "--out", out, "--threads", threads] + common)
        check(r.returncode == 0, f"import with --threads {threads} succeeds" + ("" if r.returncode == 0 else ": " + r.stderr))
        outputs.append(out)
    check(all(os.path.exists(o) for o in outputs) and sha(outputs[0]) == sha(outputs[1]),
          "the bundle is byte-identical at 1 and 2 threads")
    v = subprocess.run([inspect, "--validate", outputs[0]], capture_output=True, text=True)
    check(v.returncode == 0, "polescan-inspect --validate accepts the imported bundle" + ("" if v.returncode == 0 else ": " + v.stdout))
    before = sorted((n, sha(os.path.join(images, n))) for n in os.listdir(images))

    # Bad input: exit 2, one line naming the file and field, nothing written.
    short = os.path.join(work, "short")
    shutil.copytree(images, short)
    os.remove(os.path.join(short, "graycode_17.png"))
    odd = os.path.join(work, "odd")
    shutil.copytree(images, odd)
    write_png(os.path.join(odd, "graycode_5.png"), 32, 24, [bytes(32)] * 24)
    no_key = os.path.join(work, "no_key.xml")
    write_calibration(no_key, leave_out=("proj_int",))
    typo = os.path.join(work, "typo.json")
    with open(typo, "w") as f:
        f.write('{"projector_width": 1024, "projector_height": 768, "generator": "gray-code", '
                '"axes": [{"axis": "u", "code_bits": 10}], "white_blak": "first"}\n')
    missing = os.path.join(work, "no-such-folder")
    cases = [
        ([missing] + common, [missing, "image folder does not exist"]),
        ([short] + common, [short, "found 41 image files", "expects 42"]),
        ([odd] + common, [os.path.join(odd, "graycode_5.png"), "32 x 24 pixels, expected 64 x 48"]),
        ([images, "--sequence", seq, "--calibration", no_key], ["no_key.xml: proj_int: missing"]),
        ([images, "--sequence", typo, "--calibration", cal], ["typo.json: white_blak: unknown field"]),
        ([images] + common + ["--translation-unit", "furlong"], ["--translation-unit", "furlong"]),
        ([images, "--sequence", seq, "--calibration", cal, "--created-utc", "last tuesday"], ["--created-utc", "last tuesday"]),
        ([images] + common + ["--texture", "99"], ["--texture: frame 99 is outside 0..41"]),
    ]
    for args, expected in cases:
        out = os.path.join(work, "bad.h5")
        r = run(args + ["--out", out])
        message = r.stderr.strip()
        leftovers = [n for n in os.listdir(work) if "partial" in n or n == "bad.h5"]
        ok = (r.returncode == 2 and len(message.splitlines()) == 1 and all(e in message for e in expected)
              and not leftovers)
        check(ok, f"bad input {expected[-1]!r}: exit 2, one line naming it, nothing written"
              + ("" if ok else f" (got {r.returncode}: {message!r}, leftovers {leftovers})"))

    after = sorted((n, sha(os.path.join(images, n))) for n in os.listdir(images))
    check(before == after, "the input images are unchanged")

finish()
