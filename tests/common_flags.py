#!/usr/bin/python3
"""Every polescan tool answers --help and --version with exit 0, offers
--threads and --summary, and exits 2 with one line on stderr for an unknown
option."""
import os
import subprocess
import sys

bin_dir = sys.argv[1]
tools = sorted(t for t in os.listdir(bin_dir) if t.startswith("polescan-"))
failures = 0
for tool in tools:
    path = os.path.join(bin_dir, tool)
    help_run = subprocess.run([path, "--help"], capture_output=True, text=True)
    version_run = subprocess.run([path, "--version"], capture_output=True, text=True)
    bad_run = subprocess.run([path, "--no-such-option"], capture_output=True, text=True)
    ok = (help_run.returncode == 0 and "Exit codes" in help_run.stdout and "--threads" in help_run.stdout
          and "--summary" in help_run.stdout
          and version_run.returncode == 0 and version_run.stdout.startswith(tool + " ")
          and bad_run.returncode == 2 and len(bad_run.stderr.strip().splitlines()) == 1)
    print(("ok   " if ok else "FAIL ") + tool)
    if not ok:
        print(help_run.returncode, version_run.stdout, bad_run.returncode, bad_run.stderr)
    failures += not ok
print(f"{len(tools) - failures}/{len(tools)} tools follow the common flags")
sys.exit(1 if failures or not tools else 0)
