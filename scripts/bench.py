"""The benchmark driver behind scripts/bench (see there)."""
import os
import subprocess
import sys
import tempfile
import time

root = sys.argv[1]
only = set(sys.argv[2:])
bin_dir = os.path.join(root, "build", "bin")
out_dir = os.path.join(root, "build", "bench")
os.makedirs(out_dir, exist_ok=True)
lines = []


def report(line=""):
    print(line, flush=True)
    lines.append(line)


def timed(command):
    """Runs a command; returns (wall seconds, peak RSS MB of that process, stdout)."""
    start = time.monotonic()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        child = subprocess.Popen(command, stdout=out, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.monotonic() - start
        out.seek(0)
        err.seek(0)
        if os.waitstatus_to_exitcode(status) != 0:
            raise SystemExit(f"failed: {' '.join(command)}\n{err.read().decode()}")
        return wall, usage.ru_maxrss / 1024.0, out.read().decode()


def bench_acquire(work):
    report("## polescan-acquire: one subject through a rig (2 cores)")
    report("")
    report("| rig | rangefinders | frames | image | subject | wall s | peak MB | bundle MB | target |")
    report("|---|---|---|---|---|---|---|---|---|")
    for rig, image, frames, target in (("yamauchi2007", "640 x 480", 22, "<= 10 s, <= 60 MB"),
                                       ("quad1280", "1280 x 1024", 22, "reported")):
        for subject in (["--sample", "0", "--seed", "1"], ["--cylinder"]):
            bundle = os.path.join(work, f"{rig}.h5")
            truth = os.path.join(work, f"truth-{rig}")
            command = [os.path.join(bin_dir, "polescan-acquire"), "--rig",
                       os.path.join(root, "datasets", "rigs", f"{rig}.json"), "--out", bundle, "--truth", truth] + subject
            wall, peak, _ = timed(command)
            size = os.path.getsize(bundle) / 1e6
            count = 12 if rig == "yamauchi2007" else 16
            name = "sampled body" if subject[0] == "--sample" else "calibration cylinder"
            report(f"| {rig} | {count} | {frames} | {image} | {name} | {wall:.2f} | {peak:.0f} | {size:.1f} | {target} |")
    report("")


with tempfile.TemporaryDirectory() as work:
    if not only or "acquire" in only:
        bench_acquire(work)

with open(os.path.join(out_dir, "results.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
