"""A calibration file (format/calibration.md) holding a range bundle's
nominal poses and models, for running polescan-fuse without calibrating."""
import json

import h5py

from checks import as_str


def calibration_from(range_h5, path, rig_id=None):
    """A calibration file with the bundle's nominal poses and models (format/calibration.md)."""
    with h5py.File(range_h5, "r") as f:
        rangefinders = []
        for rid in f["rangefinders"].attrs["ids"]:
            g = f["rangefinders"][rid]
            cam, proj = g["camera"], g["projector"]
            lens = lambda h: {"width": int(h.attrs["width"]), "height": int(h.attrs["height"]),
                              "K": h["K"][()].tolist(), "distortion": h["distortion"][()].tolist()}
            rangefinders.append({"id": as_str(rid), "world_from_camera": g["nominal_world_from_camera"][()].tolist(),
                                 "camera": lens(cam),
                                 "projector": {"kind": as_str(proj.attrs["kind"]), "coded_axes": as_str(proj.attrs["coded_axes"]),
                                               "lens": lens(proj)},
                                 "camera_from_projector": proj["camera_from_projector"][()].tolist()})
        doc = {"format_name": "polescan-calibration", "format_version": "1.0.0",
               "rig_id": rig_id or as_str(f.attrs["rig_id"]), "session_id": as_str(f.attrs["session_id"]),
               "target": {"target_id": "nominal"}, "rangefinders": rangefinders}
    json.dump(doc, open(path, "w"))
