"""The benchmark driver behind scripts/bench (see there)."""
import json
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


def bench_decode(work):
    """Decoding speed against OpenCV on the same stack (Google Benchmark, minimum of
    repetitions), the memory-bandwidth bound, and whole captures through polescan-decode."""
    report("## polescan-decode")
    report("")
    program = os.path.join(root, "build", "benchmarks", "polescan-decode-bench")
    # Repetitions of every row interleaved at random, so that one burst of the
    # machine's noise cannot spoil all of a row's runs.
    out = subprocess.run([program, "--benchmark_repetitions=8", "--benchmark_enable_random_interleaving=true",
                          "--benchmark_format=json"],
                         capture_output=True, text=True, check=True).stdout
    best = {}
    labels = {}
    per_block = {}  # the kernel loops on their own: ns per block
    for run in json.loads(out)["benchmarks"]:
        if run.get("run_type") != "iteration" or run.get("error_occurred"):
            continue
        name = run["run_name"].replace("/real_time", "").replace("/iterations:2", "")
        assert run["time_unit"] == "ms", run["time_unit"]
        best[name] = min(best.get(name, 1e30), float(run["real_time"]))
        labels[name] = run.get("label", "")
        if "ns_per_block" in run:
            per_block[name] = min(per_block.get(name, 1e30), float(run["ns_per_block"]))
    megapixels = 1280 * 1024 / 1e6
    opencv = {n: best[f"BM_OpenCvGetProjPixel/{n}"] for n in (1, 2)}
    memcpy = {n: best[f"BM_MemcpyStack/{n}"] for n in (1, 2)}
    report("Stack: 1280 x 1024 camera, OpenCV GrayCodePattern for a 1024 x 768 projector (10 + 10 bits with inverses,")
    report("white, black: 42 frames, 55 MB), blurred and noisy. Minimum over 8 repetitions, interleaved at random\n"
           "across the rows, ms per megapixel.")
    report("Ratios thread for thread: against OpenCV and the memcpy of the stack at the row's thread count.")
    report("")
    report("| decoder | threads | ms / MP | OpenCV / this | this / memory bound |")
    report("|---|---|---|---|---|")

    def row(label, threads, t):
        report(f"| {label} | {threads} | {t / megapixels:.1f} | {opencv[threads] / t:.1f} | {t / memcpy[threads]:.1f} |")

    for n in (1, 2):
        row("OpenCV 4.6 GrayCodePattern::getProjPixel, every pixel", n, opencv[n])
    for args, label in (("1/0/0", "polescan whole-stripe"), ("2/0/0", "polescan whole-stripe"),
                        ("1/1/0", "polescan sub-stripe (default)"), ("2/1/0", "polescan sub-stripe (default)"),
                        ("2/1/1", "polescan sub-stripe, slot-mates' foreign-light tests")):
        row(label, int(args[0]), best[f"BM_PolescanDecode/{args}"])
    for k in range(3):
        name = f"BM_PolescanDecodeInstructionSet/{k}"
        if name in best:
            row(f"polescan sub-stripe, {labels[name]} kernel", 2, best[name])
    # The stack's first 256 rows, which stay in cache: ms per MP of the crop, against the full stack's bound.
    for args, label in (("1/0", "polescan whole-stripe, 1280 x 256 crop in cache"),
                        ("1/1", "polescan sub-stripe, 1280 x 256 crop in cache")):
        name = f"BM_PolescanDecodeCached/{args}"
        if name in best:
            row(label, int(args[0]), best[name] * 4)  # as per 1280 x 1024
    for n in (1, 2):
        label = "memcpy of the stack (the bandwidth bound)" if n == 1 else "memcpy of the stack, two halves at once"
        report(f"| {label} | {n} | {memcpy[n] / megapixels:.2f} | | 1.0 |")
    report("")
    report(f"At 2 threads the sub-stripe decode is {opencv[2] / best['BM_PolescanDecode/2/1/0']:.1f}x as fast as OpenCV "
           f"and at {best['BM_PolescanDecode/2/1/0'] / memcpy[2]:.1f}x the memcpy bound; the whole-stripe decode "
           f"{opencv[2] / best['BM_PolescanDecode/2/0/0']:.1f}x and {best['BM_PolescanDecode/2/0/0'] / memcpy[2]:.1f}x. "
           f"One thread against OpenCV's one: {opencv[1] / best['BM_PolescanDecode/1/1/0']:.1f}x sub-stripe.")
    report("")
    if per_block:
        report("The AVX-512 kernel's two hottest loops on their own, on synthetic data of the stack's width "
               "(minimum over the repetitions, ns per block; 1 thread):")
        report("")
        report("| loop | block | data in L1 | in L2 / L3 | from memory |")
        report("|---|---|---|---|---|")
        for benchmark, loop, block, rows in (
                ("BM_FitMomentsLoop", "fit's moments and line (FitMomentsAvx512, window 3)", "16 pixels", (1, 72, 1024)),
                ("BM_SweepPairLoop", "pass 1's sweep of a pair of bits (SweepPairAvx512)", "64 pixels", (1, 64, 1024))):
            figures = [per_block.get(f"{benchmark}/{n}") for n in rows]
            report(f"| {loop} | {block} | " + " | ".join("" if f is None else f"{f:.1f}" for f in figures) + " |")
        report("")
        # What 2x the bound leaves for the sub-stripe work: a sub-stripe decode does all that the
        # whole-stripe one does (read every frame, bits, contrast, masks, code words, output) and
        # then its edges, fits and tests. The moments loop runs once per pixel and axis: two axes,
        # 1e6 / 16 blocks per megapixel, shared out over the threads.
        moments = per_block.get("BM_FitMomentsLoop/72")
        if moments is not None:
            report("What 2x the memcpy bound leaves for the sub-stripe work, in this run (ms per MP; the whole-stripe "
                   "decode is what every decoder of the stack must do at least):")
            report("")
            report("| threads | 2 x memcpy - whole-stripe (the room) | sub-stripe - whole-stripe (the work) | "
                   "work / room | the moments loop alone |")
            report("|---|---|---|---|---|")
            for n in (1, 2):
                whole, sub = best[f"BM_PolescanDecode/{n}/0/0"], best[f"BM_PolescanDecode/{n}/1/0"]
                room = (2 * memcpy[n] - whole) / megapixels
                work_ms = (sub - whole) / megapixels
                ratio = f"{work_ms / room:.1f}" if room > 0 else "no room"
                report(f"| {n} | {room:.2f} | {work_ms:.2f} | {ratio} | {moments * 2 / 16 / n:.2f} |")
            report("")
    report("Whole captures (read, decode, triangulate, write the range bundle):")
    report("")
    # POLESCAN_BASELINE_DECODE=/path/to/an/older/polescan-decode: that binary's runs alternate with this
    # one's on the same captures, in the same run, and the table gains their ratio.
    baseline = os.environ.get("POLESCAN_BASELINE_DECODE")
    if baseline and not os.access(baseline, os.X_OK):
        raise SystemExit(f"POLESCAN_BASELINE_DECODE: {baseline}: not an executable")
    repetitions = 5 if baseline else 3
    extra = " | baseline wall s | this / baseline" if baseline else ""
    report(f"| rig | subject | rangefinders | image | decode wall s (min of {repetitions}) | peak MB | points | "
           f"range bundle MB{extra} |")
    report("|---|---|---|---|---|---|---|---|" + ("---|---|" if baseline else ""))
    for rig, image in (("yamauchi2007", "640 x 480"), ("quad1280", "1280 x 1024")):
        bundle = os.path.join(work, f"decode-{rig}.h5")
        truth = os.path.join(work, f"decode-truth-{rig}")
        subprocess.run([os.path.join(bin_dir, "polescan-acquire"), "--rig",
                        os.path.join(root, "datasets", "rigs", f"{rig}.json"), "--out", bundle, "--truth", truth,
                        "--sample", "0", "--seed", "1"], check=True, capture_output=True)
        range_path = os.path.join(work, f"range-{rig}.h5")
        # The capture just written goes to disk first: its writeback would otherwise run during the decode.
        # Minimum wall of 3 runs (one run varies by a third here), the largest peak.
        subprocess.run(["sync"], check=True)
        runs, baseline_runs = [], []
        for _ in range(repetitions):
            for program, into in ((baseline, baseline_runs), (os.path.join(bin_dir, "polescan-decode"), runs)):
                if not program:
                    continue
                if os.path.exists(range_path):
                    os.remove(range_path)
                into.append(timed([program, bundle, "--out", range_path]))
        wall, peak, text = min(r[0] for r in runs), max(r[1] for r in runs), runs[-1][2]
        points = text.split(" points")[0].split(", ")[-1]
        count = 12 if rig == "yamauchi2007" else 16
        tail = ""
        if baseline:
            baseline_wall = min(r[0] for r in baseline_runs)
            tail = f" {baseline_wall:.2f} | {wall / baseline_wall:.2f} |"
        report(f"| {rig} | sampled body | {count} | {image} | {wall:.2f} | {peak:.0f} | {points} | "
               f"{os.path.getsize(range_path) / 1e6:.1f} |{tail}")
    report("")


def bench_calibrate(work):
    """polescan-calibrate on a decoded capture of the cylinder: wall time (minimum of 5 runs), peak memory,
    Table 1 and the worst pose error against the truth."""
    report("## polescan-calibrate: the rig from one capture of the cylinder (2 cores)")
    report("")
    report("| rig | rangefinders | wall s (min of 5) | peak MB | shared points | Table 1 mean mm (eq. 1 / adjusted) | "
           "worst pose error eq. 1 | worst pose error adjusted |")
    report("|---|---|---|---|---|---|---|---|")
    for rig in ("yamauchi2007", "quad1280"):
        bundle, truth = os.path.join(work, f"cyl-{rig}.h5"), os.path.join(work, f"cyl-truth-{rig}")
        range_path, out = os.path.join(work, f"cyl-range-{rig}.h5"), os.path.join(work, f"cal-{rig}.json")
        subprocess.run([os.path.join(bin_dir, "polescan-acquire"), "--rig",
                        os.path.join(root, "datasets", "rigs", f"{rig}.json"), "--out", bundle, "--truth", truth,
                        "--cylinder", "--seed", "1"], check=True, capture_output=True)
        subprocess.run([os.path.join(bin_dir, "polescan-decode"), bundle, "--out", range_path], check=True,
                       capture_output=True)
        runs = [timed([os.path.join(bin_dir, "polescan-calibrate"), range_path, "--target",
                       os.path.join(root, "datasets", "targets", "yamauchi2007-cylinder.json"), "--out", out,
                       "--truth", truth]) for _ in range(5)]
        cal = json.load(open(out))
        t1 = cal["table1"]
        errors = cal["pose_error_against_truth"]
        worst = {k: (max(e[k]["rotation_deg"] for e in errors), max(e[k]["position_mm"] for e in errors))
                 for k in ("least_squares", "bundle_adjusted")}
        report(f"| {rig} | {len(cal['rangefinders'])} | {min(r[0] for r in runs):.2f} | {max(r[1] for r in runs):.0f} | "
               f"{t1['bundle_adjusted']['points']} | {t1['least_squares']['mean_mm']:.3f} / "
               f"{t1['bundle_adjusted']['mean_mm']:.3f} | {worst['least_squares'][0]:.4f} deg, "
               f"{worst['least_squares'][1]:.3f} mm | {worst['bundle_adjusted'][0]:.4f} deg, "
               f"{worst['bundle_adjusted'][1]:.3f} mm |")
    report("")


def bench_range_bundle():
    report("## range bundle I/O: 12 x 640 x 480 (Google Benchmark, build/benchmarks/polescan-range-bundle-bench)")
    report("")
    program = os.path.join(root, "build", "benchmarks", "polescan-range-bundle-bench")
    out = subprocess.run([program, "--benchmark_format=json"], capture_output=True, text=True, check=True).stdout
    report("| operation | scene | ms | file MB |")
    report("|---|---|---|---|")
    for run in json.loads(out)["benchmarks"]:
        name = run["run_name"].replace("/real_time", "")
        scene = {"0": "sample (47k points per view)", "1": "worst case (every pixel, noisy)"}.get(name.split("/")[-1], "sample")
        size = f"{run['file_MB']:.1f}" if "file_MB" in run else ""
        report(f"| {name.split('/')[0].replace('BM_', '')} | {scene} | {run['real_time']:.0f} | {size} |")
    report("")


OPEN3D_POISSON = """
import sys
import open3d
cloud = open3d.io.read_point_cloud(sys.argv[1])
mesh, _ = open3d.geometry.TriangleMesh.create_from_point_cloud_poisson(cloud, depth=int(sys.argv[3]))
if len(mesh.triangles) == 0:
    sys.exit("open3d: no triangles")
open3d.io.write_triangle_mesh(sys.argv[2], mesh)
"""


def bench_poisson(work):
    """polescan-poisson-mesh against its peers on the same cloud in the same run: a 1.5 M point cloud (the paper's
    count) of the median man, 0.25 mm noise along the normal, soles and armpits missing; depth 10, 2 threads each.
    Accuracy both ways over the captured area (within 3 mm of a sample), against the true body surface."""
    report("## polescan-poisson-mesh: 1.5 M oriented points of the median man, depth 10, 2 threads")
    report("")
    surface_data = os.path.join(root, "build", "tests", "surface_data")
    cloud, truth = os.path.join(work, "poisson-cloud.ply"), os.path.join(work, "poisson-truth.ply")
    subprocess.run([surface_data, "cloud", "--body", "male", "--points", "1500000", "--noise-mm", "0.25", "--seed", "1",
                    "--out", cloud, "--truth", truth], check=True, capture_output=True)
    os.environ["OMP_NUM_THREADS"] = "2"
    candidates = [
        ("polescan-poisson-mesh", lambda out: [os.path.join(bin_dir, "polescan-poisson-mesh"), cloud, "--out", out,
                                               "--depth", "10", "--threads", "2"]),
        ("colmap poisson_mesher", lambda out: ["colmap", "poisson_mesher", "--input_path", cloud, "--output_path", out,
                                               "--PoissonMeshing.depth", "10", "--PoissonMeshing.trim", "0",
                                               "--PoissonMeshing.color", "0", "--PoissonMeshing.num_threads", "2"]),
        ("Open3D create_from_point_cloud_poisson", lambda out: ["/usr/bin/python3", "-c", OPEN3D_POISSON, cloud, out, "10"]),
        ("PCL pcl::Poisson", lambda out: [os.path.join(root, "build", "benchmarks", "polescan-pcl-poisson"), cloud, out,
                                          "10", "2"]),
    ]
    have_open3d = subprocess.run(["/usr/bin/python3", "-c", "import open3d"], capture_output=True).returncode == 0
    results = {}
    report("| implementation | wall s | peak MB | vertices | faces | closed 2-manifold | mesh -> truth mean / p99 mm | "
           "truth -> mesh mean / p99 mm |")
    report("|---|---|---|---|---|---|---|---|")
    for name, command in candidates:
        if name.startswith("Open3D") and not have_open3d:
            report(f"| {name} | not run: python3-open3d is not installed | | | | | | |")
            continue
        out = os.path.join(work, "poisson-" + name.split()[0] + ".ply")
        wall, peak, _ = timed(command(out))
        # colmap exits 0 even when it writes nothing: judge the output, not the exit code.
        if not os.path.exists(out) or os.path.getsize(out) < 1000:
            report(f"| {name} | {wall:.1f} | {peak:.0f} | no mesh written | | | | |")
            continue
        a = json.loads(subprocess.run([surface_data, "accuracy", out, "--truth", truth, "--cloud", cloud],
                                      check=True, capture_output=True, text=True).stdout)
        results[name] = (wall, a)
        report(f"| {name} | {wall:.1f} | {peak:.0f} | {a['vertices']} | {a['faces']} | "
               f"{'yes' if a['closed_manifold'] else 'no: ' + a['topology']} | "
               f"{a['mesh_to_truth']['mean_mm']:.3f} / {a['mesh_to_truth']['p99_mm']:.3f} | "
               f"{a['truth_to_mesh']['mean_mm']:.3f} / {a['truth_to_mesh']['p99_mm']:.3f} |")
    report("")
    peers = [n for n in ("colmap poisson_mesher", "Open3D create_from_point_cloud_poisson") if n in results]
    if "polescan-poisson-mesh" in results and peers:
        fastest = min(peers, key=lambda n: results[n][0])
        ours, theirs = results["polescan-poisson-mesh"], results[fastest]
        better = all(ours[1][w][k] <= theirs[1][w][k] for w in ("mesh_to_truth", "truth_to_mesh")
                     for k in ("mean_mm", "p99_mm"))
        report(f"polescan / fastest of colmap and Open3D ({fastest}): {ours[0] / theirs[0]:.2f}x the time "
               f"(target <= 1.0x), accuracy {'equal or better both ways' if better else 'WORSE in some figure'}.")
        report("")


with tempfile.TemporaryDirectory() as work:
    if not only or "range-bundle" in only:
        bench_range_bundle()
    if not only or "acquire" in only:
        bench_acquire(work)
    if not only or "decode" in only:
        bench_decode(work)
    if not only or "calibrate" in only:
        bench_calibrate(work)
    if not only or "poisson" in only:
        bench_poisson(work)

with open(os.path.join(out_dir, "results.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
