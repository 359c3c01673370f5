"""A result directory as the report scripts see it (study/result_dir.hpp has the C++ side).

A directory holds one complete run when its marker (summary.json, sweep.json) exists and the
manifest in the marker's "run" object ("run_id", "files": name, bytes, fnv1a64) matches the files.
check_run_directory() says so or raises DirectoryError with one sentence naming the directory and
what is missing or wrong. The report's own files are listed in report_files.json (ReportFiles),
each name entered before its file is written, so the next `insmc` run into the directory removes
exactly them, even after a report that was killed halfway. Every file is written as
DIR/.NAME.<16 hex digits>.tmp and renamed, so two processes never share a temporary.
"""

import json
import os

import numpy as np

REPORT_FILES = "report_files.json"
LOCK_FILE = ".insmc.lock"

FNV_OFFSET = 14695981039346656037
FNV_PRIME = 1099511628211
_MASK = (1 << 64) - 1
_CHUNK = 1 << 20


class DirectoryError(RuntimeError):
    """The directory does not hold a complete run; the message says which file and why."""


# ---- FNV-1a 64, as study::fnv1a64 ----

def _prefix_xor(bits):
    """Inclusive prefix xor of a 0/1 np.uint8 array, 64 elements per word: within a word by
    doubling shifts, across words by the parity of the words before."""
    n = bits.size
    words = np.packbits(np.concatenate([bits, np.zeros(-n % 64, np.uint8)]), bitorder="little").view("<u8").copy()
    for s in (1, 2, 4, 8, 16, 32):
        words ^= words << np.uint64(s)
    parity = (words >> np.uint64(63)) & np.uint64(1)  # xor of the whole word
    before = np.bitwise_xor.accumulate(parity) ^ parity
    words ^= np.uint64(0) - before  # all ones where the words before have odd parity
    return np.unpackbits(words.view(np.uint8), bitorder="little")[:n]


_POWERS = {}


def _powers(m):
    """P^m .. P^1 mod 2^64 (numpy's uint64 products wrap), cached: most chunks have one size."""
    if m not in _POWERS:
        _POWERS[m] = np.multiply.accumulate(np.full(m, FNV_PRIME, dtype=np.uint64))[::-1].copy()
    return _POWERS[m]


def _fnv1a64_chunk(h, data):
    """FNV-1a 64 of `data` (np.uint8) from state h, vectorised.

    h_{i+1} = (h_i xor b_i) * P mod 2^64. The xor changes only the low byte, by
    d_i = (l_i xor b_i) - l_i with l_i = h_i mod 256, so h_m = h_0 P^m + sum_i d_i P^(m-i). The low
    bytes follow l_{i+1} = ((l_i xor b_i) * P) mod 256 alone; P is odd, so bit k of a product is
    bit k of the factor xor a function of its lower bits: bit k of every l_i is a prefix xor once
    the lower bits are known. Eight vector passes instead of a Python loop per byte (2 MB/s)."""
    m = data.size
    if m == 0:
        return h
    low = np.zeros(m + 1, dtype=np.uint8)
    l0 = h & 0xFF
    p_low = np.uint16(FNV_PRIME & 0xFF)
    for k in range(8):
        y = ((low[:m] ^ data) & np.uint8((1 << k) - 1)).astype(np.uint16)
        carry = ((y * p_low) >> np.uint16(k)).astype(np.uint8) & np.uint8(1)
        step = ((data >> np.uint8(k)) & np.uint8(1)) ^ carry
        start = (l0 >> k) & 1
        low[0] |= np.uint8(start << k)
        low[1:] |= (_prefix_xor(step) ^ np.uint8(start)) << np.uint8(k)
    d = ((low[:m] ^ data).astype(np.int64) - low[:m].astype(np.int64)).astype(np.uint64)
    with np.errstate(over="ignore"):
        tail = int(np.sum(d * _powers(m), dtype=np.uint64))
    return (h * pow(FNV_PRIME, m, 1 << 64) + tail) & _MASK


def fnv1a64(data, h=FNV_OFFSET):
    """FNV-1a 64 of bytes, continuing from h."""
    arr = np.frombuffer(bytes(data), dtype=np.uint8)
    for i in range(0, arr.size, _CHUNK):
        h = _fnv1a64_chunk(h, arr[i:i + _CHUNK])
    return h


def file_fnv1a64_hex(path):
    h = FNV_OFFSET
    with open(path, "rb") as f:
        while True:
            block = f.read(_CHUNK)
            if not block:
                break
            h = fnv1a64(block, h)
    return f"{h:016x}"


# ---- Reading the marker and checking its manifest ----

def _lock_words(directory):
    """What the lock file says about the run holding (or last holding) the directory, or ''."""
    try:
        with open(os.path.join(directory, LOCK_FILE), encoding="utf-8", errors="replace") as f:
            fields = dict(line.rstrip("\n").split(" ", 1) for line in f if " " in line)
    except OSError:
        return ""
    pid = fields.get("pid", "")
    if not pid.isdigit():
        return ""
    try:
        os.kill(int(pid), 0)
        alive = True
    except ProcessLookupError:
        alive = False
    except PermissionError:
        alive = True
    who = f"pid {pid}, started {fields.get('started', '?')}: {fields.get('command', '?')}"
    return (f"a run is writing it now ({who}); build the report when it has finished" if alive
            else f"the run that wrote it ({who}) died before finishing; run insmc into it again")


def load_marker(directory, marker, what):
    """The marker's JSON (a dict), or DirectoryError for a missing directory, a missing or unreadable
    marker, naming `what` the directory should hold ("an `insmc run`")."""
    if not os.path.isdir(directory):
        raise DirectoryError(f"{directory}: no such directory")
    path = os.path.join(directory, marker)
    if not os.path.isfile(path):
        visible = [n for n in os.listdir(directory) if not n.startswith(".")]
        lock = _lock_words(directory)
        if lock:
            raise DirectoryError(f"{directory}: no {marker}, so no complete run: {lock}")
        if not visible:
            raise DirectoryError(f"{directory}: empty: no {marker} (write {what} into it first)")
        raise DirectoryError(f"{directory}: no {marker}, so it holds no complete run (its run did not finish, or it is "
                             f"not the directory of {what}); run insmc into it again")
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except json.JSONDecodeError as e:
        raise DirectoryError(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from e
    except (OSError, UnicodeDecodeError) as e:
        raise DirectoryError(f"{path}: cannot read: {e}") from e
    if not isinstance(data, dict):
        raise DirectoryError(f"{path}: not a JSON object")
    return data


def check_manifest(directory, marker_data, marker):
    """Every file the marker's run.files lists exists with its size and FNV-1a 64. A marker without
    a manifest (written before insmc kept one) is taken as it is. Returns the run id or None."""
    run = marker_data.get("run")
    if not isinstance(run, dict) or "files" not in run:
        return None
    files = run["files"]
    if not isinstance(files, list):
        raise DirectoryError(f"{os.path.join(directory, marker)}: run.files is not a list")
    for e in files:
        name = e.get("name") if isinstance(e, dict) else None
        if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
            raise DirectoryError(f"{os.path.join(directory, marker)}: run.files has an entry without a plain file name: {e!r}")
        path = os.path.join(directory, name)
        if not os.path.isfile(path):
            raise DirectoryError(f"{directory}: {name} is missing, though {marker} lists it: the run's files are incomplete")
        size = os.path.getsize(path)
        if size != e.get("bytes"):
            raise DirectoryError(f"{directory}: {name} has {size} bytes, {marker} says {e.get('bytes')}: it is truncated "
                                 f"or another run's; the directory does not hold one consistent run")
        digest = file_fnv1a64_hex(path)
        if digest != e.get("fnv1a64"):
            raise DirectoryError(f"{directory}: {name} has FNV-1a 64 {digest}, {marker} says {e.get('fnv1a64')}: it is "
                                 f"another run's or was changed; the directory does not hold one consistent run")
    return run.get("run_id")


def listed(marker_data):
    """Names in the marker's manifest, or None without one."""
    run = marker_data.get("run")
    if not isinstance(run, dict) or not isinstance(run.get("files"), list):
        return None
    return [e.get("name") for e in run["files"] if isinstance(e, dict)]


# ---- Writing ----

def write_atomic(path, data):
    """str or bytes to DIR/.NAME.<16 hex>.tmp, then renamed over DIR/NAME."""
    directory, name = os.path.split(os.path.abspath(path))
    tmp = os.path.join(directory, f".{name}.{os.urandom(8).hex()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def temporary_for(path):
    """A per-process temporary beside `path`, for writers that open the file themselves (savefig)."""
    directory, name = os.path.split(os.path.abspath(path))
    return os.path.join(directory, f".{name}.{os.urandom(8).hex()}.tmp")


class ReportFiles:
    """DIR/report_files.json: the files a report script made in DIR. add(name) enters a name (and
    rewrites the list atomically) before the file is written, so no file of the report is ever on
    disk unlisted. Names a previous report listed stay listed: their files may still be there."""

    def __init__(self, directory, script, run_id):
        self.directory, self.script, self.run_id = directory, script, run_id
        self.files = []
        try:
            with open(os.path.join(directory, REPORT_FILES), encoding="utf-8") as f:
                old = json.load(f)
            if isinstance(old, dict) and isinstance(old.get("files"), list):
                self.files = [n for n in old["files"] if isinstance(n, str)]
        except (OSError, ValueError):
            pass

    def add(self, name):
        if name in self.files:
            return
        self.files.append(name)
        doc = {"format": "insmc-report-files-1", "script": self.script, "run_id": self.run_id, "files": self.files}
        write_atomic(os.path.join(self.directory, REPORT_FILES), json.dumps(doc, indent=1) + "\n")
