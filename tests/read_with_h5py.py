#!/usr/bin/python3
"""Reads capture bundles with h5py, following only format/capture-bundle.md.

It knows nothing of polescan's code: if this passes, a lab can read its
archive in ten years with any HDF5 binding. Checks root attributes, the rig
group, each rangefinder's models, the sequence description and one frame:
a plain pattern and its inverse must be complementary where the projector
reaches, as the sequence says.
"""
import json
import sys

import h5py
import numpy as np

ALLOWED_FILTERS = {"gzip", "shuffle", "fletcher32"}
ROLES = {"white", "black", "gray_code", "binary_code", "phase_shift", "other"}


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def as_str(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def read_bundle(path):
    with h5py.File(path, "r") as f:
        root = f.attrs
        check(as_str(root["format_name"]) == "polescan-capture", "format_name")
        major = int(as_str(root["format_version"]).split(".")[0])
        check(major == 1, "format_version major")
        for name in ("created_utc", "writer", "subject_id", "session_id", "rig_id", "kind"):
            check(name in root, f"root attribute {name}")
        check(as_str(root["kind"]) in ("subject", "calibration-target"), "kind")

        rig = f["rig"]
        check(as_str(rig.attrs["rig_id"]) == as_str(root["rig_id"]), "rig_id agrees")
        slots = int(rig.attrs["num_time_slots"])
        description = json.loads(as_str(rig.attrs["description_json"]))
        check(description["rig_id"] == as_str(root["rig_id"]), "description_json rig_id")
        poles = set(rig["poles"].keys())
        for pole in poles:
            p = rig["poles"][pole].attrs
            check(p["position_mm"].shape == (2,), "pole position")
            check(np.isfinite(p["heading_rad"]), "pole heading")

        ids = [as_str(x) for x in f["rangefinders"].attrs["ids"]]
        check(sorted(ids) == sorted(f["rangefinders"].keys()), "ids list the rangefinder groups")
        for rf_id in ids:
            g = f["rangefinders"][rf_id]
            check(as_str(g.attrs["pole"]) in poles, "pole exists")
            check(0 <= int(g.attrs["time_slot"]) < slots, "time slot in range")
            cam = g["camera"]
            width, height = int(cam.attrs["width"]), int(cam.attrs["height"])
            K = cam["K"][()]
            check(K.shape == (3, 3) and K[2, 2] == 1 and K[1, 0] == 0, "K upper triangular")
            check(cam["distortion"].shape == (5,), "distortion k1 k2 p1 p2 k3")
            proj = g["projector"]
            check(as_str(proj.attrs["kind"]) in ("laser-slit-scanner", "projector"), "projector kind")
            coded = as_str(proj.attrs["coded_axes"])
            T = proj["camera_from_projector"][()]
            R = T[:3, :3]
            check(np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.allclose(T[3], [0, 0, 0, 1]), "rigid pose")
            W = g["nominal_world_from_camera"][()]
            check(np.allclose(W[:3, :3].T @ W[:3, :3], np.eye(3), atol=1e-9), "rigid world pose")

            seq = g["sequence"]
            roles = [as_str(x) for x in seq["role"].asstr()[()]]
            axes = [as_str(x) for x in seq["axis"].asstr()[()]]
            bits = seq["bit"][()]
            inverse = seq["inverse"][()]
            check(set(roles) <= ROLES, "roles known")
            check(set(seq["axes"].keys()) == set(coded), "sequence codes the projector's axes")

            frames = g["frames"]
            n = len(roles)
            check(frames.shape == (n, height, width), "stack shape [frame, row, column]")
            check(frames.dtype in (np.uint8, np.uint16), "stack dtype")
            check(frames.chunks == (1, height, width), "one frame per chunk")
            filters = set(frames._filters.keys())
            check(filters <= ALLOWED_FILTERS and "fletcher32" in filters, f"built-in filters only: {filters}")
            check(g["timestamps_s"].shape == (n,) and np.all(np.diff(g["timestamps_s"][()]) >= 0), "timestamps")
            check(g["exposure_s"].shape == (n,) and np.all(g["exposure_s"][()] > 0), "exposures")
            texture = g["texture"]
            check(texture.shape[:2] == (height, width) and texture.shape[2] in (1, 3), "texture shape")

            # One frame, read and interpreted by the sequence alone.
            white = frames[roles.index("white")].astype(np.int32)
            black = frames[roles.index("black")].astype(np.int32)
            lit = (white - black) > 0.25 * (white.max() - black.min())
            check(lit.mean() > 0.3, "the white frame lights the scene")
            for axis in sorted(set(coded)):
                code_bits = int(seq["axes"][axis].attrs["code_bits"])
                plain = [i for i in range(n) if axes[i] == axis and bits[i] == code_bits - 1 and inverse[i] == 0]
                inv = [i for i in range(n) if axes[i] == axis and bits[i] == code_bits - 1 and inverse[i] == 1]
                check(len(plain) == 1 and len(inv) == 1, f"axis {axis}: MSB plain and inverse present")
                p = frames[plain[0]].astype(np.int32)
                q = frames[inv[0]].astype(np.int32)
                on = p > q
                check(np.all((on | (q > p))[lit]), "pattern and inverse differ everywhere lit")
                check(0.2 < on[lit].mean() < 0.8, "the MSB splits the lit area")
                tolerance = 1 + 0.01 * white.max()
                check(np.all(np.abs((p + q) - (white + black))[lit] <= tolerance), "pattern + inverse = white + black")
        prov = f["provenance"].attrs
        check("tool" in prov and "version" in prov, "provenance")
        json.loads(as_str(prov["inputs_json"]))
    print(f"{path}: read with h5py {h5py.__version__}: {len(ids)} rangefinders, ok")


if __name__ == "__main__":
    for bundle in sys.argv[1:]:
        read_bundle(bundle)
