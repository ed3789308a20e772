#!/usr/bin/python3
"""polescan-calibrate through its command line, on a simulated capture of the
paper's cylinder: a calibration file with Table 1 and the pose errors, the
same bytes on a re-run, the COLMAP export surviving `colmap model_converter`
to binary and back with the poses intact, and bad input giving one line
naming the file (exit 2) with nothing written."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from checks import check, finish, nothing_written, one_line_error, sha

calibrate, decode, acquire, rigs, target, board = sys.argv[1:7]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True)


def quaternion_matrix(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


with tempfile.TemporaryDirectory() as work:
    capture, truth, range_h5 = (os.path.join(work, n) for n in ("cylinder.h5", "truth", "range.h5"))
    r = run(acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--cylinder", "--seed", "1", "--out", capture,
            "--truth", truth)
    check(r.returncode == 0, "acquire the cylinder")
    r = run(decode, capture, "--out", range_h5)
    check(r.returncode == 0, "decode it")
    range_sha = sha(range_h5)

    out, colmap = os.path.join(work, "cal.json"), os.path.join(work, "colmap")
    r = run(calibrate, range_h5, "--target", target, "--out", out, "--truth", truth, "--colmap", colmap)
    check(r.returncode == 0, "calibrate exits 0")
    print(r.stdout)
    cal = json.load(open(out))
    check(cal["format_name"] == "polescan-calibration" and cal["format_version"].startswith("1."), "format name and version")
    check(cal["source_range_sha256"] == range_sha, "records the range bundle's sha256")
    check(len(cal["rangefinders"]) == 12, "12 rangefinders")
    t1 = cal["table1"]
    check(t1["bundle_adjusted"]["points"] >= 80 and t1["bundle_adjusted"]["mean_mm"] <= 0.5,
          f"Table 1: {t1['bundle_adjusted']['points']} shared points, mean {t1['bundle_adjusted']['mean_mm']:.3f} mm")
    errors = cal["pose_error_against_truth"]
    check(len(errors) == 12 and all(e["bundle_adjusted"]["rotation_deg"] <= 0.05 and
                                    e["bundle_adjusted"]["position_mm"] <= 0.5 for e in errors),
          "every pose within 0.05 deg and 0.5 mm of the truth")
    check("Table 1, least squares" in r.stdout and "pose error against the truth" in r.stdout, "prints Table 1 and pose errors")
    check(sha(range_h5) == range_sha, "the range bundle is not modified")

    # Same bytes again.
    out2, colmap2 = os.path.join(work, "cal2.json"), os.path.join(work, "colmap2")
    r = run(calibrate, range_h5, "--target", target, "--out", out2, "--truth", truth, "--colmap", colmap2)
    check(r.returncode == 0 and sha(out) == sha(out2), "a re-run writes the same bytes")
    check(all(sha(os.path.join(colmap, f)) == sha(os.path.join(colmap2, f))
              for f in ("cameras.txt", "images.txt", "points3D.txt")), "... and the same COLMAP files")

    # The COLMAP export: to binary and back with colmap itself; every pose survives.
    binary, back = os.path.join(work, "bin"), os.path.join(work, "back")
    os.makedirs(binary)
    os.makedirs(back)
    subprocess.run(["colmap", "model_converter", "--input_path", colmap, "--output_path", binary, "--output_type", "BIN"],
                   capture_output=True)
    subprocess.run(["colmap", "model_converter", "--input_path", binary, "--output_path", back, "--output_type", "TXT"],
                   capture_output=True)
    check(all(os.path.getsize(os.path.join(binary, f)) > 0 for f in ("cameras.bin", "images.bin", "points3D.bin")
              if os.path.exists(os.path.join(binary, f))) and len(os.listdir(binary)) == 3, "colmap wrote a binary model")
    images = {}
    if os.path.exists(os.path.join(back, "images.txt")):
        lines = [l for l in open(os.path.join(back, "images.txt")) if not l.startswith("#")]
        for header in lines[0::2]:
            f = header.split()
            if len(f) >= 10:
                images[f[9]] = (np.array([float(v) for v in f[1:5]]), np.array([float(v) for v in f[5:8]]))
    worst_angle, worst_centre = 0.0, 0.0
    for rf in cal["rangefinders"]:
        m = np.array(rf["world_from_camera"])
        if rf["id"] not in images:
            worst_angle = float("inf")
            continue
        q, t = images[rf["id"]]
        r_cw = quaternion_matrix(*q)
        # COLMAP holds camera_from_world: its inverse is world_from_camera.
        rel = r_cw @ m[:3, :3]
        worst_angle = max(worst_angle, np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1)))
        worst_centre = max(worst_centre, np.linalg.norm(-r_cw.T @ t - m[:3, 3]))
    check(len(images) == 12 and worst_angle < 1e-6 and worst_centre < 1e-6,
          f"COLMAP round trip keeps every pose (worst {worst_angle:.1e} rad, {worst_centre:.1e} mm)")
    points = [l for l in open(os.path.join(back, "points3D.txt")) if not l.startswith("#")] if os.path.exists(
        os.path.join(back, "points3D.txt")) else []
    shared = sum(1 for l in points if len(l.split()) >= 12)
    check(len(points) >= 100 and all(len(l.split()) >= 10 for l in points) and shared >= 40,
          f"{len(points)} target corners come back as points with tracks, {shared} seen by two or more rangefinders")

    # Bad input: one line naming the file, exit 2, nothing written.
    bad_out = os.path.join(work, "bad.json")
    r = run(calibrate, os.path.join(work, "missing.h5"), "--target", target, "--out", bad_out)
    check(one_line_error(r, "missing.h5") and nothing_written(bad_out), "missing range bundle: one line, nothing written")
    r = run(calibrate, range_h5, "--target", os.path.join(work, "missing.json"), "--out", bad_out)
    check(one_line_error(r, "missing.json") and nothing_written(bad_out), "missing target: one line, nothing written")
    bad_target = os.path.join(work, "target.json")
    t = json.load(open(target))
    t["chart"]["columns"] = 15
    json.dump(t, open(bad_target, "w"))
    r = run(calibrate, range_h5, "--target", bad_target, "--out", bad_out)
    check(one_line_error(r, "target.json", "columns") and nothing_written(bad_out), "odd chart columns: names the field")
    # A rangefinder whose texture shows nothing: named; neither the file nor the COLMAP folder appear.
    blank = os.path.join(work, "blank.h5")
    shutil.copy(range_h5, blank)
    with h5py.File(blank, "r+") as f:
        f["rangefinders/P2-1/texture"][...] = 40
    bad_colmap = os.path.join(work, "bad-colmap")
    r = run(calibrate, blank, "--target", target, "--out", bad_out, "--colmap", bad_colmap)
    check(one_line_error(r, "blank.h5", "rangefinder P2-1", "at least 12 needed") and nothing_written(bad_out) and
          not os.path.exists(bad_colmap), "a rangefinder without target corners is named; nothing written")
    # A subject's range bundle is not a calibration target.
    subject, subject_range = os.path.join(work, "s.h5"), os.path.join(work, "s-range.h5")
    run(acquire, "--rig", os.path.join(rigs, "tiny2.json"), "--sample", "0", "--seed", "1", "--out", subject,
        "--truth", os.path.join(work, "s-truth"))
    run(decode, subject, "--out", subject_range)
    r = run(calibrate, subject_range, "--target", target, "--out", bad_out)
    check(one_line_error(r, "s-range.h5", "not a calibration target") and nothing_written(bad_out),
          "a subject's range bundle is refused")

    # Intrinsics from three board captures in front of P1-2 (a laser slit scanner: the camera alone).
    boards = []
    for k in range(3):
        b, b_range = os.path.join(work, f"board-{k}.h5"), os.path.join(work, f"board-{k}-range.h5")
        run(acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--board", f"P1-2:{k}", "--seed", "1", "--out", b,
            "--truth", os.path.join(work, f"board-{k}-truth"))
        run(decode, b, "--out", b_range)
        boards.append(b_range)
    intrinsics = os.path.join(work, "intrinsics.json")
    r = run(calibrate, "--intrinsics", *boards, "--rangefinder", "P1-2", "--target", board, "--out", intrinsics)
    check(r.returncode == 0, "intrinsics from three boards exit 0")
    print(r.stdout)
    i = json.load(open(intrinsics)) if os.path.exists(intrinsics) else {}
    check(i.get("format_name") == "polescan-intrinsics" and i.get("views_used") == 3 and i.get("camera_rms_px", 1) < 0.2
          and not i.get("projector_calibrated", True), "the camera's intrinsics, the slit scanner left to its factory values")
    fx = i.get("camera", {}).get("K", [[0]])[0][0]
    check(abs(fx / 811.0 - 1) < 0.01, f"focal length {fx:.1f} px within 1% of the true 811 px from three views")
    r = run(calibrate, "--intrinsics", *boards[:2], "--rangefinder", "P1-2", "--target", board, "--out", bad_out)
    check(one_line_error(r, "2 usable views", "board-0-range.h5") and nothing_written(bad_out), "two boards are too few")
    r = run(calibrate, "--intrinsics", *boards, "--rangefinder", "P9-9", "--target", board, "--out", bad_out)
    check(one_line_error(r, "board-0-range.h5", "P9-9") and nothing_written(bad_out), "an unknown rangefinder is named")

finish()
