"""Write files and directories so that a failure never leaves a half-written one.

A directory is built under a hidden temporary name beside its final one, ``.NAME.partial-PID-XXXX``,
and renamed into place only when complete. Replacing an existing directory swaps the two names in one
atomic step where the system can (Linux ``renameat2(RENAME_EXCHANGE)``), so ``NAME`` is a whole
directory -- the old or the new -- at every instant; elsewhere it takes two renames, and a process
killed between them leaves ``NAME`` missing with the complete new directory parked as
``.NAME.ready-PID`` and the old one as ``.NAME.old-PID``, which the next write of ``NAME`` (or
:func:`recover`) finishes. Leftovers of processes that no longer run -- partial directories of a killed
run, old copies -- are removed by the next write of the same name.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _publish(path: Path, mode: int) -> None:
    """Give a temporary file/directory (created 0600/0700) the permissions a plain create would."""
    os.chmod(path, mode & ~_umask())


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _leftovers(final: Path) -> list[tuple[str, int, Path]]:
    """``(kind, pid, path)`` of the temporary siblings of ``final`` (kinds: partial, ready, old)."""
    pat = re.compile(rf"^\.{re.escape(final.name)}\.(partial|ready|old)-(\d+)(?:-.*)?$")
    out = []
    if final.parent.is_dir():
        for q in final.parent.iterdir():
            m = pat.match(q.name)
            if m:
                out.append((m.group(1), int(m.group(2)), q))
    return out


def recover(final: str | Path) -> list[Path]:
    """Finish or undo what a dead process left of a replace of ``final``; remove its partial
    directories. Returns what was removed or restored."""
    final = Path(final)
    dead = [(k, pid, q) for k, pid, q in _leftovers(final) if not _pid_alive(pid)]
    touched = []
    for kind, _, q in sorted(dead, key=lambda d: {"ready": 0, "old": 1, "partial": 2}[d[0]]):
        if kind == "ready" and not final.exists():
            os.replace(q, final)                        # the new directory was complete: publish it
        elif kind == "old" and not final.exists():
            os.replace(q, final)                        # killed mid-swap with nothing newer: keep the old
        else:
            shutil.rmtree(q, ignore_errors=True)
        touched.append(q)
    return touched


def _exchange(a: Path, b: Path) -> bool:
    """Swap the names ``a`` and ``b`` atomically; ``False`` where the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    return False


@contextmanager
def atomic_dir(final: str | Path, *, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary directory beside ``final``; rename it into place on success.

    On any exception the temporary directory is removed and ``final`` is left
    exactly as it was. With ``overwrite`` an existing ``final`` is replaced
    only once the new one is complete (see the module docstring).
    """
    final = Path(final)
    recover(final)
    if final.exists() and not overwrite:
        raise FileExistsError(str(final))
    final.parent.mkdir(parents=True, exist_ok=True)
    pid = os.getpid()
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-{pid}-", dir=final.parent))
    try:
        yield tmp
        _publish(tmp, 0o777)
        if not final.exists():
            os.replace(tmp, final)
        elif _exchange(tmp, final):
            shutil.rmtree(tmp, ignore_errors=True)      # tmp now holds the old directory
        else:
            ready = final.with_name(f".{final.name}.ready-{pid}")
            old = final.with_name(f".{final.name}.old-{pid}")
            os.replace(tmp, ready)
            os.replace(final, old)
            os.replace(ready, final)
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file and a rename."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        _publish(Path(tmp), 0o666)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
