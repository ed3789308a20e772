"""What the command-line tests share: named checks that print ok/FAIL and are
counted, file digests, and the exit status."""
import hashlib
import sys

failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def finish():
    """Prints the failure count and exits non-zero when there is any."""
    print(f"{len(failures)} failure(s)")
    sys.exit(1 if failures else 0)
