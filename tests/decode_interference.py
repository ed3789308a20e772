#!/usr/bin/python3
"""Foreign light on the paper's rig, through polescan-decode --truth: where a
slot-mate's projector also lights the surface, points are masked or right
(never off by more than 5 mm), and without the foreign-light tests they
would be wrong (so the check can fail)."""
import os
import re
import subprocess
import sys
import tempfile

from checks import check, finish

decode, acquire, rigs = sys.argv[1:4]

# A row of the --truth table: id, lit px, valid on lit, RMS @1 m (n), RMS,
# p99, max, > 5 mm, then "shadowed / no surface / interfered (> 5 mm)".
ROW = re.compile(r"^\s+(\S+)\s+(\d+)\s+(\d+)\s+\S+\s+\(\s*\d+\)\s+\S+\s+\S+\s+\S+\s+(\d+)\s+"
                 r"(\d+) / (\d+) / (\d+) \((\d+)\)\s*$")


def errors(capture, truth, *flags):
    """Totals over the views: lit, valid on lit, own-lit > 5 mm, valid shadowed, valid interfered, interfered > 5 mm."""
    with tempfile.TemporaryDirectory() as out:
        r = subprocess.run([decode, capture, "--out", os.path.join(out, "r.h5"), "--truth", truth, *flags],
                           capture_output=True, text=True)
    check(r.returncode == 0, f"decode {' '.join(flags) or '(defaults)'} exits 0")
    rows = [ROW.match(line) for line in r.stdout.split("error against the truth")[-1].splitlines()]
    rows = [m for m in rows if m]
    check(len(rows) == 12, f"12 views in the truth table (got {len(rows)})")
    total = [sum(int(m.group(k)) for m in rows) for k in (2, 3, 4, 5, 7, 8)]
    print("  lit %d, valid on lit %d, own-lit > 5 mm %d, valid shadowed %d, valid interfered %d (> 5 mm %d)" %
          tuple(total))
    return total


with tempfile.TemporaryDirectory() as work:
    capture = os.path.join(work, "s.h5")
    truth = os.path.join(work, "truth")
    r = subprocess.run([acquire, "--rig", os.path.join(rigs, "yamauchi2007.json"), "--sample", "0", "--seed", "1",
                        "--out", capture, "--truth", truth], capture_output=True, text=True)
    check(r.returncode == 0, "acquire a subject through the paper's rig")

    lit, valid, own_wrong, shadowed, interfered, interfered_wrong = errors(capture, truth)
    check(interfered > 0, "some valid points are lit by a slot-mate too (the case is exercised)")
    check(interfered_wrong == 0, "no valid point lit by a slot-mate is off by more than 5 mm")
    check(shadowed == 0, "no valid point where the own projector does not light the surface")
    check(own_wrong <= valid // 1000, "at most 0.1% of the own-lit points off by more than 5 mm")
    check(valid >= lit * 93 // 100, "at least 93% of the lit pixels keep a point")

    # The medium-bit test alone (the coarsest bits' bound, its spreading and
    # the failed-neighbour rule off) leaves foreign-lit points wrong.
    _, valid_alone, _, _, _, wrong_alone = errors(capture, truth, "--interference-coarse-ratio", "0",
                                                   "--interference-grow-ratio", "0", "--failed-neighbours", "0")
    check(wrong_alone > 0, "without the foreign-light tests some foreign-lit points are wrong")
    check(valid >= valid_alone * 99 // 100, "the tests cost at most 1% of the points")

finish()
