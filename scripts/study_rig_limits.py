"""What a study's clouds cannot show (scripts/study.py prints it; also on its own):
the crown (the true stature minus the cloud's highest point) and the crotch (the
distance from the true crotch point to the nearest cloud point), per subject.
Measurements taken there come from the fitted template's extrapolation, not
from data.

    /usr/bin/python3 scripts/study_rig_limits.py build/bench/study
"""
import glob
import json
import os
import sys

import numpy as np

PLY_TYPES = {"float": "<f4", "double": "<f8", "uchar": "u1", "char": "i1", "int": "<i4", "uint": "<u4",
             "short": "<i2", "ushort": "<u2"}


def cloud_xyz(path):
    """The vertices of a binary little-endian PLY cloud (format/cloud.md), n x 3."""
    with open(path, "rb") as f:
        count, props, element = 0, [], None
        while True:
            words = f.readline().decode("latin1").split()
            if words == ["end_header"]:
                break
            if words[:1] == ["element"]:
                element = words[1]
                if element == "vertex":
                    count = int(words[2])
            elif words[:1] == ["property"] and element == "vertex":
                props.append((words[2], PLY_TYPES[words[1]]))
        data = np.frombuffer(f.read(count * np.dtype(props).itemsize), dtype=np.dtype(props), count=count)
    return np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float64)


def rig_limits(study_dir):
    """Lines of a markdown table: the unseen crown and crotch over the study's subjects."""
    crown, crotch = [], []
    for d in sorted(glob.glob(os.path.join(study_dir, "S*"))):
        truth = os.path.join(d, "truth", "measurements.json")
        cloud = os.path.join(d, "cloud.ply")
        if not (os.path.exists(truth) and os.path.exists(cloud)):
            continue
        t = json.load(open(truth))
        xyz = cloud_xyz(cloud)
        crown.append(t["dimensions_mm"]["stature"] - xyz[:, 2].max())
        crotch.append(np.linalg.norm(xyz - np.array(t["landmarks_mm"]["crotch"]), axis=1).min())
    if not crown:
        return []
    rows = ["| what the rig does not see | subjects | mean mm | SD mm | min mm | median mm | max mm |",
            "|---|---|---|---|---|---|---|"]
    for name, v in (("crown: true stature minus the cloud's top", crown),
                    ("crotch: true crotch point to the nearest cloud point", crotch)):
        v = np.array(v)
        rows.append(f"| {name} | {len(v)} | {v.mean():.1f} | {v.std(ddof=1):.1f} | {v.min():.1f} | "
                    f"{np.median(v):.1f} | {v.max():.1f} |")
    return rows


if __name__ == "__main__":
    print("\n".join(rig_limits(sys.argv[1])))
