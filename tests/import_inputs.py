"""The inputs of polescan-import that tests write: a 64 x 48 capture of
OpenCV's Gray-code sequence for a 1024 x 768 projector (PNG files written
here, no imaging library needed) and its OpenCV FileStorage calibration."""
import os
import struct
import zlib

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


