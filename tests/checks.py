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


class WriteWatch:
    """The kernel's word (inotify, on each file's inode, so through any hard link)
    on whether files were opened for writing, written, moved or deleted:
    events() lists "path: what" for each since the watch began."""
    KINDS = {0x2: "written", 0x8: "opened for writing", 0x400: "deleted", 0x800: "moved"}

    def __init__(self, paths):
        import ctypes
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self.libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if self.fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1")
        self.paths = {}
        for p in paths:
            wd = self.libc.inotify_add_watch(self.fd, os.fsencode(p), sum(self.KINDS))
            if wd < 0:
                raise OSError(ctypes.get_errno(), "inotify_add_watch " + p)
            self.paths[wd] = p

    def events(self):
        import struct
        found = []
        while True:
            try:
                data = os.read(self.fd, 65536)
            except BlockingIOError:
                return found
            at = 0
            while at < len(data):
                wd, mask, _, length = struct.unpack_from("iIII", data, at)
                at += 16 + length
                for bit, what in self.KINDS.items():
                    if mask & bit:
                        found.append(f"{self.paths.get(wd, wd)}: {what}")

    def close(self):
        os.close(self.fd)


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
