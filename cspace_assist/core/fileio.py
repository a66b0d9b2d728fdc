"""Files in and out: bounded reading of input files, atomic writing of output files.

Reading treats every file as hostile: only regular files (a FIFO or a device would block or
never end), at most `MAX_INPUT_BYTES`, UTF-8 text, JSON of bounded nesting.
Writing is atomic: a reader sees the old file or the new one, never half of one; a folder of
results (the bench's, a study report's) is written whole and swapped in (`replace_folder`).
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
import shutil
import stat
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .errors import InputFileError, LockHeld

__all__ = [
    "MAX_INPUT_BYTES",
    "MAX_NAME_BYTES",
    "MAX_PATH_BYTES",
    "InputFileError",
    "LockHeld",
    "atomic_write_bytes",
    "atomic_write_text",
    "csv_text",
    "file_lock",
    "name_problem",
    "parent_problem",
    "parse_json",
    "read_input_text",
    "replace_folder",
    "writable_folder_problem",
]

#: The largest input file read (bytes): a scene of 100,000 vertices takes about 5 MB.
MAX_INPUT_BYTES = 64 * 2**20
#: Temporary files of interrupted atomic writes older than this (seconds) are removed.
_STALE_AFTER_S = 60.0


def read_input_text(path: str | os.PathLike[str]) -> str:
    """Return the UTF-8 text of a regular file of at most `MAX_INPUT_BYTES`.

    Raises
    ------
    InputFileError
        With field ``"file"``: missing, not a regular file, too large, unreadable, or not
        UTF-8 text (the message says which).
    """
    name = os.fspath(path)
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputFileError("file", f"cannot be read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError("file", "not a regular file")
        if info.st_size > MAX_INPUT_BYTES:
            raise InputFileError("file", f"too large: {info.st_size} bytes (at most "
                                         f"{MAX_INPUT_BYTES})")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise InputFileError("file", f"cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_INPUT_BYTES:
        raise InputFileError("file", f"too large (more than {MAX_INPUT_BYTES} bytes)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError("file", f"not UTF-8 text (byte {exc.start}: "
                                     f"{data[exc.start:exc.start + 1]!r})") from None


def parse_json(text: str) -> Any:
    """Parse JSON text; NaN, Infinity, integers too long for a float and duplicate keys refused.

    Nesting is bounded by the interpreter's recursion limit (about 1000 levels), reported as
    a problem, not a crash. An object with a key twice is refused (JSON readers differ on
    which one wins; the file means two things).

    Examples
    --------
    >>> try:
    ...     parse_json('{"name": "a", "name": "b"}')
    ... except InputFileError as exc:
    ...     print(exc)
    not valid JSON: the key 'name' appears twice in an object

    Raises
    ------
    InputFileError
        With field ``"json"``.
    """
    try:
        return json.loads(text, parse_int=_parse_int, parse_constant=_refuse_constant,
                          object_pairs_hook=_unique_keys)
    except RecursionError:
        raise InputFileError("json", "nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, an integer too long, a NaN, ...
        raise InputFileError("json", f"not valid JSON: {exc}") from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """Return an object's pairs as a dict, refusing a key that comes twice."""
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        twice = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise ValueError(f"the key {twice[:40]!r} appears twice in an object")
    return out


def _parse_int(literal: str) -> int | float:
    if len(literal.lstrip("-")) > 300:  # beyond any float: 1e308 has 309 digits
        raise ValueError(f"the number {literal[:12]}... has {len(literal)} digits")
    return int(literal)


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def csv_text(rows: list[dict[str, Any]]) -> str:
    """Return rows of the same keys as CSV text: a header of the first row's keys, then rows."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


#: The longest name of one file or folder (bytes: Linux's NAME_MAX, and most file systems'),
#: and of a whole path (PATH_MAX less its terminating byte).
MAX_NAME_BYTES = 255
MAX_PATH_BYTES = 4095


def name_problem(path: str | os.PathLike[str]) -> str | None:
    """Return why ``path`` cannot name a file (a name in it too long), or None if it can.

    Examples
    --------
    >>> name_problem("results/" + "x" * 300 + ".json")
    'a name in it is 305 bytes long; at most 255'
    >>> name_problem("results/p.json") is None
    True
    """
    raw = os.fsencode(path)
    if len(raw) > MAX_PATH_BYTES:
        return f"it is {len(raw)} bytes long; a path has at most {MAX_PATH_BYTES}"
    longest = max((len(part) for part in raw.split(b"/")), default=0)
    if longest > MAX_NAME_BYTES:
        return f"a name in it is {longest} bytes long; at most {MAX_NAME_BYTES}"
    return None


def parent_problem(path: str | os.PathLike[str]) -> str | None:
    """Return why nothing can be created at ``path`` (its parent folder), or None if it can."""
    problem = name_problem(path)
    if problem:
        return problem
    target = Path(path)
    folder = target.resolve().parent
    if not folder.is_dir():
        return f"the folder {target.parent} does not exist"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"the folder {target.parent} is not writable"
    return None


def writable_folder_problem(path: str | os.PathLike[str]) -> str | None:
    """Return why a file cannot be written at ``path`` (a folder, or its folder), or None."""
    if problem := name_problem(path):  # before is_dir, which raises on such a name
        return problem
    return "is a folder" if Path(path).is_dir() else parent_problem(path)


def _remove_stale_temporaries(target: Path) -> None:
    """Remove temporary files that an interrupted write of ``target`` left behind."""
    now = time.time()
    for stale in target.parent.glob(f".{target.name}.*.tmp"):
        try:
            if now - stale.stat().st_mtime > _STALE_AFTER_S:
                stale.unlink()
        except OSError:
            pass


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and durably; return the path.

    The bytes go to a temporary file in the same folder, which is flushed to disk and then
    renamed over ``path`` (``os.replace`` is atomic on POSIX and Windows). On any error the
    temporary file is removed and ``path`` is left as it was; temporary files that a killed
    process left behind (older than a minute) are removed on the next write.
    """
    target = Path(path)
    _remove_stale_temporaries(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0o600; give the file the usual permissions
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically; see `atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def replace_folder(out: str | os.PathLike[str],
                   write_set: Callable[[Path], list[Path]]) -> list[Path]:
    """Write a folder's files with ``write_set`` into a staging folder, then swap it in.

    ``write_set(staging)`` writes every file into the empty folder ``staging`` (beside
    ``out``) and returns them; the staging folder then takes ``out``'s place by renames, so a
    reader never sees two sets mixed, and a set that fails, or a process killed (SIGTERM and
    SIGINT included) while it writes, leaves ``out`` as it was and no staging folder behind.
    Staging and old folders that a process killed by SIGKILL left are removed first. Returns
    the files written, under ``out``.
    """
    from .processes import terminate_as_exit

    root = Path(out)
    parent = root.resolve().parent
    for kind in ("staging", "old"):  # left by a killed process
        for stale in parent.glob(f".{root.name}.{kind}-*"):
            shutil.rmtree(stale, ignore_errors=True)
    staging = parent / f".{root.name}.staging-{os.getpid()}"
    with terminate_as_exit():
        try:
            staging.mkdir()
            written = write_set(staging)
            if root.exists():
                old = parent / f".{root.name}.old-{os.getpid()}"
                os.replace(root, old)
                try:
                    os.replace(staging, root)
                except BaseException:
                    os.replace(old, root)  # the earlier set back in its place
                    raise
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(staging, root)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    return [root / p.relative_to(staging) for p in written]


@contextmanager
def file_lock(path: str | os.PathLike[str], *, wait: bool) -> Iterator[None]:
    """Hold an exclusive lock on the file ``path`` (made if missing) for the ``with`` block.

    The lock is the operating system's (``flock``): it ends with the block, or with the
    process however it ends, so a crash never leaves a stale lock behind. With ``wait`` the
    call waits for another holder to let go; without it, it raises `LockHeld` at once.

    Raises
    ------
    LockHeld
        Without ``wait``, when another process holds the lock.
    OSError
        When the lock file cannot be made or opened.
    """
    fd = os.open(os.fspath(path), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise LockHeld(os.fspath(path)) from None
        yield
    finally:
        os.close(fd)  # closing lets go of the lock
