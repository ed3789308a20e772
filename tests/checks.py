"""What the command-line tests share: named checks that print ok/FAIL and are
counted, file digests, the refusal of bad input, and the exit status."""
import hashlib
import os
import sys

failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def as_str(value):
    """An HDF5 string as h5py gives it (bytes for the fixed-length strings polescan writes) as str."""
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def error_lines(result):
    """The non-blank lines a finished tool printed on stderr."""
    return [line for line in result.stderr.splitlines() if line.strip()]


def one_line_error(result, *needles):
    """Exit 2 with one error line holding every needle."""
    lines = error_lines(result)
    return result.returncode == 2 and len(lines) == 1 and all(n in lines[0] for n in needles)


def nothing_written(path):
    """Neither the output nor a temporary of it (a sibling named after it, hidden or not) exists."""
    name = os.path.basename(path)
    folder = os.path.dirname(path) or "."
    return not os.path.exists(path) and not any(n.startswith(name) or n.startswith("." + name) for n in os.listdir(folder))


def check_refused(result, target, needle, what):
    """Bad input: exit 2, one line naming `needle`, nothing written at `target`."""
    lines = error_lines(result)
    check(result.returncode == 2, f"{what}: exit 2 (got {result.returncode})")
    check(len(lines) == 1 and needle in lines[0], f"{what}: one line naming {needle!r}: {lines}")
    check(nothing_written(target), f"{what}: nothing written")


def read_ply_header(f):
    """The header lines of a PLY file open for binary reading, through end_header; f is left at the body."""
    header = []
    while True:
        line = f.readline().decode().rstrip("\n")
        header.append(line)
        if line == "end_header" or not line and f.peek(1) == b"":
            return header


def finish():
    """Prints the failure count and exits non-zero when there is any."""
    print(f"{len(failures)} failure(s)")
    sys.exit(1 if failures else 0)
