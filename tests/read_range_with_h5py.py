#!/usr/bin/python3
"""Reads range bundles with h5py, following only format/range-bundle.md.

It knows nothing of polescan's code: if this passes, a lab can read its range
images in ten years with any HDF5 binding. Checks the root attributes, each
rangefinder's attributes, models, pixel datasets, storage and every mask rule,
and the geometry the spec promises for the sample bundles of
tests/write_range_samples.cc: a valid point projected with the camera model
lands on its pixel centre (column, row), and projected into the projector
(camera_from_projector^-1, projector model) gives its projector_px on every
coded axis, in the order of coded_axes.
"""
import json
import re
import sys

import h5py
import numpy as np

ALLOWED_FILTERS = {"gzip", "shuffle", "fletcher32"}
REASONS = 2 | 4 | 8 | 16 | 32 | 64
COUNTS = {"valid_pixels": 1, "low_contrast_pixels": 2, "saturated_pixels": 4, "impossible_code_pixels": 8,
          "unreliable_bit_pixels": 16, "inconsistent_pixels": 32, "interfered_pixels": 64}
PIXEL_DATASETS = ("xyz_mm", "projector_px", "contrast", "residual_px", "mask", "texture")


def check(condition, message):
    if not condition:
        raise AssertionError(message)


def as_str(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def rigid(m):
    r = m[:3, :3]
    return m.shape == (4, 4) and np.allclose(r.T @ r, np.eye(3), atol=1e-6) and np.linalg.det(r) > 0 and \
        np.allclose(m[3], [0, 0, 0, 1])


def project(K, distortion, points):
    """The spec's lens model: device-frame points [n, 3] -> pixels [n, 2]."""
    k1, k2, p1, p2, k3 = distortion
    x = points[:, 0] / points[:, 2]
    y = points[:, 1] / points[:, 2]
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    u = K[0, 0] * xd + K[0, 1] * yd + K[0, 2]
    v = K[1, 1] * yd + K[1, 2]
    return np.stack([u, v], axis=1)


def lens(group):
    K = group["K"][()]
    check(K.shape == (3, 3) and K[2, 2] == 1 and K[1, 0] == 0 and K[2, 0] == 0 and K[2, 1] == 0, "K upper triangular")
    distortion = group["distortion"][()]
    check(distortion.shape == (5,), "distortion k1 k2 p1 p2 k3")
    check(as_str(group.attrs["model"]) == "pinhole-brown-conrady", "lens model")
    return K, distortion, int(group.attrs["width"]), int(group.attrs["height"])


def check_storage(dataset, name):
    check(dataset.chunks is not None, f"{name}: chunked")
    check(dataset.chunks[1:] == dataset.shape[1:] and 1 <= dataset.chunks[0] <= dataset.shape[0],
          f"{name}: chunks of whole rows, {dataset.chunks} for {dataset.shape}")
    filters = set(dataset._filters.keys())
    check(filters <= ALLOWED_FILTERS and "fletcher32" in filters, f"{name}: built-in filters only, {filters}")


def read_bundle(path):
    with h5py.File(path, "r") as f:
        root = f.attrs
        check(as_str(root["format_name"]) == "polescan-range", "format_name")
        check(int(as_str(root["format_version"]).split(".")[0]) == 1, "format_version major")
        for name in ("writer", "subject_id", "session_id", "rig_id", "source_capture"):
            check(as_str(root[name]) != "", f"root attribute {name}")
        check(re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z", as_str(root["created_utc"])), "created_utc")
        check(as_str(root["kind"]) in ("subject", "calibration-target"), "kind")
        check(re.fullmatch(r"[0-9a-f]{64}", as_str(root["source_capture_sha256"])), "source_capture_sha256")

        ids = [as_str(x) for x in f["rangefinders"].attrs["ids"]]
        check(sorted(ids) == sorted(f["rangefinders"].keys()), "ids list the rangefinder groups")
        total_valid = 0
        for rf_id in ids:
            g = f["rangefinders"][rf_id]
            a = g.attrs
            width, height = int(a["width"]), int(a["height"])
            axes = [as_str(x) for x in a["coded_axes"]]
            bit_depth, channels = int(a["bit_depth"]), int(a["texture_channels"])
            check(as_str(a["pole"]) != "" and 0 <= int(a["time_slot"]) <= 255, "pole and slot")
            check(axes and set(axes) <= {"u", "v"} and len(set(axes)) == len(axes), "coded_axes")
            check(channels in (1, 3) and 1 <= bit_depth <= 16, "channels and bit depth")

            K, distortion, cam_w, cam_h = lens(g["camera"])
            check((cam_w, cam_h) == (width, height), "camera size equals the rangefinder's")
            check(int(g["camera"].attrs["bit_depth"]) == bit_depth, "camera bit depth")
            proj = g["projector"]
            PK, pdistortion, proj_w, proj_h = lens(proj)
            check(as_str(proj.attrs["kind"]) in ("laser-slit-scanner", "projector"), "projector kind")
            check(set(as_str(proj.attrs["coded_axes"])) == set(axes), "coded axes agree with the projector's")
            camera_from_projector = proj["camera_from_projector"][()]
            check(rigid(camera_from_projector), "camera_from_projector rigid")
            check(rigid(g["nominal_world_from_camera"][()]), "nominal_world_from_camera rigid")

            shapes = {"xyz_mm": (height, width, 3), "projector_px": (height, width, len(axes)),
                      "contrast": (height, width), "residual_px": (height, width), "mask": (height, width),
                      "texture": (height, width, channels)}
            for name in PIXEL_DATASETS:
                check(g[name].shape == shapes[name], f"{rf_id}/{name} shape {g[name].shape}")
                check_storage(g[name], f"{rf_id}/{name}")
            for name in ("xyz_mm", "projector_px", "contrast", "residual_px"):
                check(g[name].dtype == np.dtype("<f4"), f"{name} float32 little-endian")
            check(g["mask"].dtype == np.uint8, "mask uint8")
            check(g["texture"].dtype == (np.uint8 if bit_depth <= 8 else np.uint16), "texture dtype follows bit_depth")

            xyz = g["xyz_mm"][()]
            coords = g["projector_px"][()]
            contrast = g["contrast"][()]
            residual = g["residual_px"][()]
            mask = g["mask"][()]
            texture = g["texture"][()]
            valid = (mask & 1) != 0
            check(np.all(mask[valid] == 1), "a valid pixel has no other bit")
            check(np.all((mask[~valid] & REASONS) != 0), "an invalid pixel gives a reason")
            check(np.all((mask & 128) == 0), "reserved bit clear in 1.x")
            check(np.all(np.isfinite(xyz[valid])) and np.all(np.isnan(xyz[~valid])), "xyz finite iff valid")
            check(np.all(xyz[valid][:, 2] > 0), "points in front of the camera")
            check(np.all(np.isfinite(coords[valid])) and np.all(np.isnan(coords[~valid])), "projector_px finite iff valid")
            check(np.all(np.isfinite(contrast)) and np.all(np.abs(contrast) <= 1), "contrast in [-1, 1]")
            check(np.all(np.isnan(residual) | (residual >= 0)) and not np.any(np.isinf(residual)), "residual")
            check(int(texture.max()) <= 2 ** bit_depth - 1, "texture within bit depth")
            for name, bit in COUNTS.items():
                check(int(a[name]) == int(np.count_nonzero(mask & bit)), f"{name} equals the mask's count")
            # Format 1.1: the estimate and reason maps, by the spec's tables.
            if "estimate" in g or "reason" in g:
                check("estimate" in g and "reason" in g, "estimate and reason: both or neither")
                estimate, reason = g["estimate"][()], g["reason"][()]
                for name in ("estimate", "reason"):
                    check(g[name].dtype == np.uint8 and g[name].shape == (height, width), f"{name} uint8 per pixel")
                    check_storage(g[name], f"{rf_id}/{name}")
                check(np.all((estimate == 0) == ~valid) and int(estimate.max()) <= 5, "estimate 0 exactly where invalid")
                check(int(reason.max()) <= 12, "reason at most 12")
                bit_of = np.array([1, 2, 4, 8, 16, 32, 16, 16, 64, 32, 32, 64, 32], dtype=np.uint8)
                invalid_reason = reason[~valid]
                check(np.all(invalid_reason != 0) and np.all((mask[~valid] & bit_of[np.minimum(invalid_reason, 12)]) != 0),
                      "an invalid pixel's reason sets one of its mask bits")
                check(np.all(np.isin(reason[valid], (0, 4, 5, 7))), "a valid pixel's reason is none or a fallback's")
            check(valid.sum() > 100, "the sample has points")
            total_valid += int(valid.sum())

            # Geometry, from the spec's conventions alone.
            rows, columns = np.nonzero(valid)
            points = xyz[valid].astype(np.float64)
            pixels = project(K, distortion, points)
            error = np.abs(pixels - np.stack([columns, rows], axis=1)).max()
            check(error < 0.01, f"{rf_id}: xyz projects onto its pixel centre (column, row), error {error:.2g} px")
            projector_from_camera = np.linalg.inv(camera_from_projector)
            in_projector = points @ projector_from_camera[:3, :3].T + projector_from_camera[:3, 3]
            projected = project(PK, pdistortion, in_projector)
            for index, axis in enumerate(axes):
                column = 0 if axis == "u" else 1
                error = np.abs(projected[:, column] - coords[valid][:, index]).max()
                check(error < 0.01, f"{rf_id}: projector_px axis {axis} is the projector's projection, error {error:.2g}")
                size = proj_w if axis == "u" else proj_h
                check(np.all((coords[valid][:, index] >= -0.5) & (coords[valid][:, index] < size - 0.5)),
                      "valid projector coordinates inside the projector")
        prov = f["provenance"].attrs
        check(as_str(prov["tool"]) != "" and as_str(prov["version"]) != "", "provenance")
        if "inputs_json" in prov:
            check(isinstance(json.loads(as_str(prov["inputs_json"])), list), "inputs_json is a list")
        if "options_json" in prov:
            check(isinstance(json.loads(as_str(prov["options_json"])), dict), "options_json is an object")
    print(f"{path}: read with h5py {h5py.__version__}: {len(ids)} rangefinders, {total_valid} points, ok")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: read_range_with_h5py.py RANGE.h5 ...")
    for bundle in sys.argv[1:]:
        read_bundle(bundle)
