"""Code emission: render every backend's files in memory, then write them as one set.

`write_files` guarantees that the output folder ends up holding the whole old set or the
whole new set of files, never a mix, even if kingen is killed at any point or two
kingens write into one folder at once. How:

1. **Lock.** An advisory `fcntl.flock` on the output folder's parent directory (an open
   directory, so no lock file is ever created) serialises writers into the folder; a
   second writer waits up to `LOCK_TIMEOUT` seconds, then fails with a `KingenError`.
2. **Recover.** Litter of a killed run is removed (temporary files ``.NAME.kingen-*.tmp``
   in the folder, staging folders ``.FOLDER.kingen-*.tmp`` beside it, and the
   ``.NAME.XXXXXXXX.tmp`` of earlier kingen versions for the names being written), and
   a committed journal (step 4) is completed.
3. **Swap** (the usual case: a fresh folder, or ``generated/<name>/`` from an earlier
   run). If the folder holds nothing but files named like the ones being written, the
   new set is written and fsynced into a fresh sibling ``.FOLDER.kingen-XXXXXXXX.tmp/``
   (same mode and group as the folder) and exchanged with the folder by one
   ``renameat2(RENAME_EXCHANGE)``; the old set, now under the sibling's name, is
   deleted. Files stay plain files, byte for byte what was rendered (no symlinks). A
   reader that opens the folder and reads files relative to it sees one set (or a file
   gone, if it held the old folder past the swap). The folder is a new directory
   afterwards: a file watcher on the old directory sees it deleted.
4. **Journal** (the fallback). When the folder holds anything else (your own sources
   under ``--out src/``, another model's or language's files), or the swap is not
   possible (not Linux, a file system without RENAME_EXCHANGE, a mount point, a folder
   owned by someone else, an unwritable parent, the current directory), the folder is
   never swapped, so no file kingen did not write is touched: the new files are written
   beside their targets as ``.NAME.kingen-XXXXXXXX.tmp``, a journal ``.kingen-journal``
   naming them is committed by one rename, each is renamed into place and the journal
   removed. A run killed before the commit leaves the old set; one killed after it is
   completed by the next run into the folder (or by `recover`). In this mode a reader
   can see a mixed set while the files are renamed, and after a kill until that next
   run: the price of leaving your files where they are.

Before rendering, every folded constant must be finite in each backend's precision: that
needs the whole derivation (1/a² of a tiny length is finite in double but not in float),
so it is checked here, on the lowered functions, and refused as a `ModelError` naming the
model file.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import secrets
import stat
import time
from collections.abc import Collection, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import sympy as sp

from ..model.bounds import finite_in
from ..model.errors import KingenError, ModelError
from ..model.values import Robot
from . import ir
from .backends import Backend

try:
    import fcntl
except ImportError:  # not POSIX: no lock
    fcntl = None  # type: ignore[assignment]

LOCK_TIMEOUT = 30.0  # seconds a writer waits for another one into the same folder
JOURNAL = ".kingen-journal"
_TMP = re.compile(r"\.(?P<name>.+)\.kingen-[0-9a-f]{8}\.tmp")
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _load_renameat2():
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError, TypeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


_renameat2 = _load_renameat2()


def render(robot: Robot, fns: list[ir.Function], backends: Sequence[Backend]) -> dict[str, str]:
    """All files of `backends` for the lowered functions `fns`, as name → text."""
    check_constants(robot, fns, {b.real for b in backends})
    files: dict[str, str] = {}
    for backend in backends:
        files |= backend.render(robot, fns)
    return files


_RANGE = {"double": "1.8e308", "float": "3.4e38"}


def _expressions(items) -> list[sp.Expr]:
    out: list[sp.Expr] = []
    for item in items:
        if isinstance(item, ir.Branch):
            out += [item.cond, *_expressions(item.then), *_expressions(item.otherwise)]
        else:
            out.append(item.expr)
    return out


def check_constants(robot: Robot, fns: list[ir.Function], reals: set[str]) -> None:
    """A `ModelError` naming the model file if a folded constant of `fns` is not finite
    in one of `reals` ("double", "float"); NaN, the guards' deliberate result, is kept."""
    order = [r for r in ("double", "float") if r in reals]
    for fn in fns:
        for expr in _expressions(fn.body) + [e for _, _, e in fn.writes]:
            for number in sp.sympify(expr).atoms(sp.Number):
                if number is sp.nan:
                    continue
                x = float(number)
                for real in order:
                    if not finite_in(x, real):
                        raise ModelError(
                            f"the model's constants fold to {x:.6g} in {fn.name}, which is "
                            f"not finite in {real}: expected lengths and angles whose "
                            f"products along the chain stay within ±{_RANGE[real]} (the "
                            f"range of a {real})", robot.path or "<string>")


def write_files(files: dict[str, str], outdir: str | Path) -> list[Path]:
    """Write `files` (name → text, UTF-8) into `outdir` as one set: afterwards the folder
    holds the whole new set, or on failure the whole old one (see the module docstring).
    Files get mode 0o666 & ~umask. The final paths, in the order of `files`."""
    out = Path(outdir)
    for name in files:
        _check_name(name)
    data = {name: text.encode("utf-8") for name, text in files.items()}
    out.mkdir(parents=True, exist_ok=True)
    folder = Path(os.path.realpath(out))
    with _locked(folder, out) as can_swap:
        _recover(folder, can_swap, data)
        for name in data:
            if (folder / name).is_dir() and not (folder / name).is_symlink():
                raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR),
                                        str(out / name))
        _refuse_case_twins(folder, out, data)
        if not (can_swap and _swap(folder, data)):
            _write_journalled(folder, data)
    return [out / name for name in files]


def recover(outdir: str | Path) -> None:
    """Complete or roll back an interrupted `write_files` into `outdir` and remove its
    temporary files and folders (what every `write_files` does first)."""
    folder = Path(os.path.realpath(outdir))
    if folder.is_dir():
        with _locked(folder, Path(outdir)) as can_swap:
            _recover(folder, can_swap, ())


def _refuse_case_twins(folder: Path, shown: Path, names: Collection[str]) -> None:
    """Refuse to write `arm.h` beside `ARM.h`: models whose names differ only in case
    share include guards and macros (`ARM_KINGEN_H`, `ARM_DOF`), so a program including
    both silently gets one, and a case-insensitive file system merges the files."""
    mine = {n.lower(): n for n in names}
    for entry in sorted(os.listdir(folder)):
        twin = mine.get(entry.lower())
        if twin is not None and twin != entry:
            raise KingenError(f"{entry} is already in the folder and differs from {twin} only "
                              "in case: models whose names differ only in case share include "
                              "guards and macros: expected another name or another --out "
                              "folder", str(shown))


def _check_name(name: str) -> None:
    if (not name or name in (".", "..", JOURNAL) or "/" in name or "\0" in name
            or os.sep in name or _TMP.fullmatch(name)):
        raise ValueError(f"not a plain output file name: {name!r}")


@contextmanager
def _locked(folder: Path, shown: Path) -> Iterator[bool]:
    """Hold the writers' lock for `folder`; yields whether the folder may be swapped
    (its parent could be opened and locked)."""
    try:
        fd, can_swap = os.open(folder.parent, os.O_RDONLY | os.O_DIRECTORY), True
    except OSError:  # an unreadable parent: lock the folder itself and never swap it
        fd, can_swap = os.open(folder, os.O_RDONLY | os.O_DIRECTORY), False
    try:
        deadline = time.monotonic() + LOCK_TIMEOUT
        while fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    raise KingenError(
                        f"cannot write output: another kingen has been writing into this "
                        f"folder or one beside it for {LOCK_TIMEOUT:g} s; try again when it "
                        f"has finished",
                        str(shown)) from None
                time.sleep(0.01)
        yield can_swap
    finally:
        os.close(fd)  # releases the lock


def _recover(folder: Path, can_swap: bool, names: Collection[str]) -> None:
    """Finish a committed journal, then remove kingen's litter in and beside `folder`."""
    if os.path.lexists(folder / JOURNAL):
        _roll_forward(folder)
    legacy = [re.compile(re.escape(f".{n}.") + r"[a-z0-9_]{8}\.tmp") for n in names]
    for entry in os.scandir(folder):
        if entry.is_file(follow_symlinks=False) and (
                _TMP.fullmatch(entry.name) or any(p.fullmatch(entry.name) for p in legacy)):
            _unlink(entry.path)
    if can_swap:
        stage = re.compile(re.escape(f".{folder.name}.") + r"kingen-[0-9a-f]{8}\.tmp")
        for entry in os.scandir(folder.parent):
            if stage.fullmatch(entry.name) and entry.is_dir(follow_symlinks=False):
                _remove_stage(Path(entry.path))


def _swap(folder: Path, data: dict[str, bytes]) -> bool:
    """Write `data` into a sibling folder and exchange it with `folder`; False (and
    nothing changed) if the folder holds other files or cannot be swapped."""
    if not _swappable(folder, data):
        return False
    try:
        stage = _new_stage(folder)
    except OSError:  # e.g. the parent is not writable
        return False
    try:
        for name, blob in data.items():
            _create(stage / name, blob)
        st = os.stat(folder)
        if os.stat(stage).st_gid != st.st_gid:
            os.chown(stage, -1, st.st_gid)
        os.chmod(stage, stat.S_IMODE(st.st_mode))  # after chown, which may clear set-gid
        _fsync(stage)
        _exchange(stage, folder)
    except OSError:
        _remove_stage(stage)
        return False
    except BaseException:
        _remove_stage(stage)
        raise
    if set(os.listdir(stage)) - set(data):  # a file appeared meanwhile: put it back
        _exchange(stage, folder)
        _remove_stage(stage)
        return False
    _fsync(folder.parent)
    _remove_stage(stage)
    return True


def _swappable(folder: Path, data: dict[str, bytes]) -> bool:
    if _renameat2 is None or os.path.ismount(folder):
        return False
    try:
        if os.path.samefile(folder, os.getcwd()):
            return False  # the shell's current directory would vanish
    except OSError:
        pass
    st = os.stat(folder)
    if st.st_uid != os.geteuid() or not os.access(folder, os.W_OK | os.X_OK,
                                                  effective_ids=os.access in
                                                  os.supports_effective_ids):
        return False
    return all(e.name in data and not e.is_dir(follow_symlinks=False)
               for e in os.scandir(folder))


def _new_stage(folder: Path) -> Path:
    while True:
        stage = folder.parent / f".{folder.name}.kingen-{secrets.token_hex(4)}.tmp"
        try:
            os.mkdir(stage, 0o700)
            return stage
        except FileExistsError:
            continue


def _remove_stage(stage: Path) -> None:
    """Remove a staging folder's files and the folder (anything else is left)."""
    try:
        entries = list(os.scandir(stage))
    except FileNotFoundError:
        return
    for entry in entries:
        if not entry.is_dir(follow_symlinks=False):
            _unlink(entry.path)
    try:
        os.rmdir(stage)
    except OSError as e:
        if e.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise


def _write_journalled(folder: Path, data: dict[str, bytes]) -> None:
    """Temporary files beside the targets, a journal committed by one rename, then the
    renames into place (see the module docstring)."""
    staged: list[tuple[str, str]] = []
    try:
        for name, blob in data.items():
            staged.append((_create_tmp(folder, name, blob), name))
        journal = json.dumps({"kingen-journal": 1, "rename": staged}).encode("utf-8")
        staged.append((_create_tmp(folder, JOURNAL, journal), JOURNAL))
        os.replace(folder / staged[-1][0], folder / JOURNAL)  # the commit
    except BaseException:
        if not os.path.lexists(folder / JOURNAL):  # else committed: the next run completes it
            for tmp, _ in staged:
                _unlink(folder / tmp)
        raise
    _fsync(folder)
    _roll_forward(folder)


def _roll_forward(folder: Path) -> None:
    """Rename a committed journal's files into place (again: each rename is done once),
    then remove the journal."""
    path = folder / JOURNAL
    try:
        pairs = json.loads(path.read_bytes())["rename"]
        for tmp, name in pairs:
            m = _TMP.fullmatch(tmp)
            if not (m and m["name"] == name and name not in (".", "..", JOURNAL)):
                raise ValueError(tmp)
    except (ValueError, KeyError, TypeError):
        raise KingenError(f"{JOURNAL} is not a journal kingen wrote; remove it and its "
                          f".*.kingen-*.tmp files", str(path)) from None
    for tmp, name in pairs:
        if os.path.lexists(folder / tmp):
            os.replace(folder / tmp, folder / name)
    _fsync(folder)
    _unlink(path)


def _create_tmp(folder: Path, name: str, blob: bytes) -> str:
    """A new ``.NAME.kingen-XXXXXXXX.tmp`` in `folder` holding `blob`; its name."""
    while True:
        tmp = f".{name}.kingen-{secrets.token_hex(4)}.tmp"
        try:
            _create(folder / tmp, blob)
            return tmp
        except FileExistsError:
            continue


def _create(path: Path, blob: bytes) -> None:
    """A new file (mode 0o666 & ~umask) holding `blob`, on disk."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
    try:
        view = memoryview(blob)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    except BaseException:
        os.close(fd)
        _unlink(path)
        raise
    os.close(fd)


def _exchange(a: Path, b: Path) -> None:
    """Atomically exchange two directory entries (Linux renameat2 RENAME_EXCHANGE)."""
    if _renameat2 is None:
        raise OSError(errno.ENOSYS, os.strerror(errno.ENOSYS), str(a))
    if _renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE):
        e = ctypes.get_errno()
        raise OSError(e, os.strerror(e), str(a), None, str(b))


def _fsync(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _unlink(path: str | Path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
