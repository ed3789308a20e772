#!/usr/bin/python3
"""polescan-import through its command line: a valid bundle with the same
bytes at any thread count, and for bad input exit 2 with one line naming the
file and field, and nothing written."""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

from checks import check, finish, sha

importer, inspect = sys.argv[1], sys.argv[2]
W, H, PW, PH = 64, 48, 1024, 768


def write_png(path, width, height, rows):
    """8-bit grey PNG, rows a list of bytes objects."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    raw = b"".join(b"\0" + row for row in rows)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def opencv_frames():
    """(axis, bit, inverse) of OpenCV's GrayCodePattern order for a 1024 x 768 projector, then white, black."""
    frames = []
    for axis in ("u", "v"):
        for bit in range(9, -1, -1):
            frames += [(axis, bit, False), (axis, bit, True)]
    return frames + [("white", -1, False), ("black", -1, False)]


def write_capture(folder):
    os.makedirs(folder)
    for f, (axis, bit, inverse) in enumerate(opencv_frames()):
        rows = []
        for y in range(H):
            row = bytearray()
            for x in range(W):
                if axis == "white":
                    on = True
                elif axis == "black":
                    on = False
                else:
                    s = x * PW // W if axis == "u" else y * PH // H
                    on = bool(((s ^ (s >> 1)) >> bit) & 1) != inverse
                row.append(200 if on else 30)
            rows.append(bytes(row))
        write_png(os.path.join(folder, f"graycode_{f}.png"), W, H, rows)


def matrix(name, rows, cols, values):
    return (f'<{name} type_id="opencv-matrix"><rows>{rows}</rows><cols>{cols}</cols><dt>d</dt>'
            f'<data>{" ".join(repr(float(v)) for v in values)}</data></{name}>\n')


def write_calibration(path, leave_out=()):
    entries = {
        "cam_int": (3, 3, [80, 0, 31.5, 0, 80, 23.5, 0, 0, 1]),
        "cam_dist": (1, 5, [0.01, -0.02, 0, 0, 0]),
        "proj_int": (3, 3, [1200, 0, 511.5, 0, 1200, 383.5, 0, 0, 1]),
        "proj_dist": (1, 5, [0, 0, 0, 0, 0]),
        "roration": (3, 3, [1, 0, 0, 0, 1, 0, 0, 0, 1]),
        "translation": (3, 1, [0, -100, 0]),
    }
    with open(path, "w") as f:
        f.write('<?xml version="1.0"?>\n<opencv_storage>\n')
        for name, (rows, cols, values) in entries.items():
            if name not in leave_out:
                f.write(matrix(name, rows, cols, values))
        f.write("</opencv_storage>\n")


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
