#!/usr/bin/python3
"""polescan-make-template rebuilds the shipped body template
(datasets/templates/body_template.{ply,json}) byte for byte, apart from the
tool's version line and git revision; the picture of format/template.md is
drawn; bad options give one line (exit 2) and nothing written."""
import json
import os
import subprocess
import sys
import tempfile

from checks import check, check_refused, finish

tool, templates = sys.argv[1:3]


def run(*args):
    return subprocess.run(list(args), capture_output=True, text=True)


def ply_without_comments(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = [l for l in data[:end].split(b"\n") if not l.startswith(b"comment ")]
    return b"\n".join(header), data[end:]


def sidecar_without_revision(path):
    with open(path) as f:
        sidecar = json.load(f)
    for key in ("git_revision", "version"):
        sidecar["source"]["provenance"].pop(key, None)
    return sidecar


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "body_template.ply")
    image = os.path.join(tmp, "template.png")
    summary = os.path.join(tmp, "summary.json")
    result = run(tool, "--out", out, "--image", image, "--summary", summary, "--threads", "2")
    check(result.returncode == 0, f"make-template failed: {result.stderr}")
    shipped = os.path.join(templates, "body_template.ply")
    check(ply_without_comments(out) == ply_without_comments(shipped),
          "the rebuilt template's PLY differs from datasets/templates/body_template.ply "
          "(rebuild it: polescan-make-template --out datasets/templates/body_template.ply --image "
          "format/images/body_template.png)")
    check(sidecar_without_revision(out.replace(".ply", ".json")) == sidecar_without_revision(
        shipped.replace(".ply", ".json")), "the rebuilt sidecar differs from the shipped one")
    with open(image, "rb") as f:
        check(f.read(8) == b"\x89PNG\r\n\x1a\n", "--image did not write a PNG")
    with open(summary) as f:
        figures = json.load(f)["figures"]
    check(8000 <= figures["vertices"] <= 20000, f"template has {figures['vertices']} vertices")

    bad = os.path.join(tmp, "bad.ply")
    check_refused(run(tool, "--out", bad, "--edge-mm", "-1"), bad, "target_edge_mm", "negative edge length")
    result = run(tool, "--out", os.path.join(tmp, "no", "t.ply"))
    check(result.returncode == 2 and "does not exist" in result.stderr and not os.path.exists(os.path.join(tmp, "no")),
          f"missing output folder: exit 2, one line, nothing made (got {result.returncode}: {result.stderr})")
finish()
