#!/usr/bin/python3
"""Foreign light on the paper's rig, from polescan-decode's range bundles read
with h5py against the simulator's truth: where a slot-mate's projector also
lights the surface, the sub-stripe fits are masked or right (at most 2% off
by more than 5 mm), and the codes the decoder falls back to are no worse than
the whole-stripe decode's on the same pixels; without the foreign-light tests
five times as many fits there are wrong (so the check can fail); and the
default decode keeps 99% of the own-lit pixels the whole-stripe decode gets
within a stripe."""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

from checks import as_str, check, finish

decode, acquire, rigs = sys.argv[1:4]

HIT, LIT, INTERFERED = 1, 2, 8  # truth flags (format/truth.md)
FITS = (1, 2, 3)                # fine, wide and noise fits (format/range-bundle.md, estimate)


def views(path):
    with h5py.File(path, "r") as f:
        for rid in f["rangefinders"].attrs["ids"]:
            rid = as_str(rid)
            g = f["rangefinders"][rid]
            yield rid, g["mask"][()] == 1, g["estimate"][()], g["xyz_mm"][()], g["projector_px"][()][..., 0]


def errors(range_path, truth):
    """Per view: valid, estimate and the error along the ray (mm, inf where not valid)."""
    out = {}
    with h5py.File(os.path.join(truth, "range_truth.h5"), "r") as t:
        for rid, valid, estimate, xyz, projector in views(range_path):
            g = t["rangefinders"][rid]
            depth, flags, truth_v = g["depth_mm"][()], g["flags"][()], g["projector_v"][()]
            error = np.full(valid.shape, np.inf)
            p = xyz[valid]
            error[valid] = np.linalg.norm(p - p * (depth[valid] / p[:, 2])[:, None], axis=1)
            out[rid] = (valid, estimate, error, flags, projector, truth_v)
    return out


def run_decode(capture, out, *flags):
    r = subprocess.run([decode, capture, "--out", out, *flags], capture_output=True, text=True)
    check(r.returncode == 0, f"decode {' '.join(flags) or '(defaults)'} exits 0")
    return out


with tempfile.TemporaryDirectory() as work:
    capture = os.path.join(work, "s.h5")
    truth = os.path.join(work, "truth")
    r = subprocess.run([acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--sample", "0", "--seed", "1",
                        "--out", capture, "--truth", truth], capture_output=True, text=True)
    check(r.returncode == 0, "acquire a subject through the paper's rig")

    default = errors(run_decode(capture, os.path.join(work, "default.h5")), truth)
    whole = errors(run_decode(capture, os.path.join(work, "whole.h5"), "--whole-stripe"), truth)
    alone = errors(run_decode(capture, os.path.join(work, "alone.h5"), "--interference-coarse-ratio", "0",
                              "--interference-grow-ratio", "0", "--failed-neighbours", "0"), truth)
    check(len(default) == 12, f"12 views (got {len(default)})")

    totals = dict.fromkeys(["lit", "kept", "fits", "fits_5mm", "fits_doubly", "fits_doubly_5mm", "codes_doubly",
                            "codes_doubly_5mm", "whole_doubly_5mm", "fits_shadowed", "codes_shadowed", "valid",
                            "whole_right", "whole_right_kept", "whole_right_doubly", "whole_right_doubly_kept",
                            "alone_fits_doubly_5mm", "alone_valid"], 0)
    for rid, (valid, estimate, error, flags, projector, truth_v) in default.items():
        w_valid, _, w_error, _, w_projector, _ = whole[rid]
        a_valid, a_estimate, a_error, _, _, _ = alone[rid]
        lit = (flags & LIT) > 0
        doubly = lit & ((flags & INTERFERED) > 0)
        own = lit & ~doubly
        shadowed = ((flags & HIT) > 0) & ~lit
        fit = valid & np.isin(estimate, FITS)
        code = valid & ~np.isin(estimate, FITS)
        totals["lit"] += lit.sum()
        totals["kept"] += (valid & lit).sum()
        totals["valid"] += valid.sum()
        totals["fits"] += (fit & own).sum()
        totals["fits_5mm"] += (fit & own & (error > 5)).sum()
        totals["fits_doubly"] += (fit & doubly).sum()
        totals["fits_doubly_5mm"] += (fit & doubly & (error > 5)).sum()
        totals["codes_doubly"] += (code & doubly).sum()
        totals["codes_doubly_5mm"] += (code & doubly & (error > 5)).sum()
        totals["whole_doubly_5mm"] += (code & doubly & (w_error > 5)).sum()
        totals["fits_shadowed"] += (fit & shadowed).sum()
        totals["codes_shadowed"] += (code & shadowed).sum()
        whole_right = w_valid & (np.abs(w_projector - truth_v) <= 1.0)
        right = own & whole_right
        totals["whole_right"] += right.sum()
        totals["whole_right_kept"] += (right & valid).sum()
        totals["whole_right_doubly"] += (doubly & whole_right).sum()
        totals["whole_right_doubly_kept"] += (doubly & whole_right & valid).sum()
        a_fit = a_valid & np.isin(a_estimate, FITS)
        totals["alone_fits_doubly_5mm"] += (a_fit & doubly & (a_error > 5)).sum()
        totals["alone_valid"] += a_valid.sum()
    print("  " + ", ".join(f"{k} {v}" for k, v in totals.items()))

    t = totals
    check(t["fits_doubly"] > 0, "some fits are on surface a slot-mate lights too (the case is exercised)")
    # Foreign light weaker than the swing tests' noise margin (3 sigmas of a
    # real camera's noise, docs/simulator.md) or than a third of the own
    # projector's light (the coarsest bits' bound) goes unseen: about 1% of
    # such fits are off by more than 5 mm.
    check(t["fits_doubly_5mm"] <= t["fits_doubly"] // 50,
          "at most 2% of the fits on surface a slot-mate lights too off by more than 5 mm")
    check(5 * t["fits_doubly_5mm"] <= t["alone_fits_doubly_5mm"], "the foreign-light tests remove 80% of those")
    check(t["codes_doubly_5mm"] <= t["whole_doubly_5mm"],
          "codes there: no more off by 5 mm than the whole-stripe decode's on the same pixels")
    check(t["fits_shadowed"] == 0, "no fit where the own projector does not light the surface")
    check(t["codes_shadowed"] <= t["valid"] // 2000, "codes there: at most 0.05% of the points")
    check(t["fits_5mm"] <= t["fits"] // 1000, "at most 0.1% of the own-lit fits off by more than 5 mm")
    check(t["kept"] >= t["lit"] * 93 // 100, "at least 93% of the lit pixels keep a point")
    # The interference tests also mask some surface near foreign light (and
    # under its glare) that the whole-stripe decode gets right: still 99% of
    # the own-lit pixels it gets within a stripe keep a point.
    print(f"  kept {100 * t['whole_right_kept'] / t['whole_right']:.2f}% of the {t['whole_right']} own-lit pixels the "
          "whole-stripe decode gets within a stripe")
    # Doubly lit surface is masked by design where the foreign light is
    # strong (docs/decode.md, Figures): reported, not bounded.
    print(f"  kept {100 * t['whole_right_doubly_kept'] / max(t['whole_right_doubly'], 1):.2f}% of the "
          f"{t['whole_right_doubly']} doubly lit pixels it gets within a stripe, "
          f"{100 * (t['whole_right_kept'] + t['whole_right_doubly_kept']) / (t['whole_right'] + t['whole_right_doubly']):.2f}% "
          "of all")
    check(t["whole_right_kept"] >= t["whole_right"] * 99 // 100,
          "99% of the own-lit pixels the whole-stripe decode gets within a stripe keep a point")
    # The medium-bit test alone (the coarsest bits' bound, its spreading and
    # the failed-neighbour rule off) leaves foreign-lit fits wrong.
    check(t["alone_fits_doubly_5mm"] > 0, "without the foreign-light tests some foreign-lit fits are wrong")
    check(t["valid"] >= t["alone_valid"] * 98 // 100, "the tests cost at most 2% of the points")

finish()
