"""`emit.write_files` writes a set of files whole or not at all (issue 14, item 3).

Fault injection: a forked child runs the write with every file-system call kingen makes
(os.open, write, fsync, close, replace, rename, unlink, rmdir, mkdir, chmod, chown and
the renameat2 exchange) counted, and SIGKILLs itself at call k, for every k; a write is
cut in half before the kill. Afterwards the folder must hold exactly the old set or
exactly the new set (at once in the swap case, after `emit.recover` in the journal case)
and no litter; the outcome switches from old to new exactly once, at the commit.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import io
import json
import os
import pwd
import shutil
import signal
import stat
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from kingen.cli import main
from kingen.codegen import emit
from kingen.model import writers
from kingen.model.errors import KingenError, ModelError

from helpers import ROOT

STEPS = ("open", "write", "fsync", "close", "replace", "rename", "unlink", "rmdir", "mkdir",
         "chmod", "chown")


def _set(tag: str, names=("m.c", "m.h", "m.py")) -> dict[str, str]:
    return {n: f"/* {tag} {n} */\n" + f"{tag} line of {n}\n" * 300 for n in names}


OLD = _set("old")
NEW = _set("new")
USER = {"main.c": "int main(void) { return 0; }\n", ".m.c.swp": "vim swap\n",
        "lib/util.c": "/* user */\n", ".notes.txt.abcdefgh.tmp": "not kingen's\n"}


@contextlib.contextmanager
def _inject(kill_at: int, action: str, log: list[str]) -> Iterator[None]:
    """Count kingen's file-system calls in `log`; at call `kill_at` SIGKILL the process
    ("kill": a write is half done first) or raise OSError(EIO) ("raise")."""
    real = {n: getattr(os, n) for n in STEPS}
    real_exchange = emit._exchange

    def fault(name: str, args: tuple) -> None:
        log.append(name)
        if len(log) != kill_at:
            return
        if action == "raise":
            if name == "close":  # close(2) frees the descriptor even when it fails
                real["close"](*args)
            raise OSError(errno.EIO, f"injected at {name}")
        if name == "write":
            real["write"](args[0], bytes(args[1][: len(args[1]) // 2]))
        os.kill(os.getpid(), signal.SIGKILL)

    def wrap(name: str, fn: Callable) -> Callable:
        def step(*args, **kw):
            fault(name, args)
            return fn(*args, **kw)
        return step

    for n in STEPS:
        setattr(os, n, wrap(n, real[n]))
    emit._exchange = wrap("exchange", real_exchange)
    try:
        yield
    finally:
        for n in STEPS:
            setattr(os, n, real[n])
        emit._exchange = real_exchange


def _fork(fn: Callable[[], object], kill_at: int = 0) -> tuple[str, list[str], object]:
    """Run `fn` in a forked child, killed at its `kill_at`-th file-system call (0: never);
    ("killed" | "done" | "error", the calls it made, its result or error)."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into pytest
        code = 1
        try:
            os.close(r)
            log: list[str] = []
            try:
                with _inject(kill_at, "kill", log):
                    result = fn()
                report = {"log": log, "result": result}
            except Exception as e:
                report = {"log": log, "error": f"{type(e).__name__}: {e}",
                          "errno": getattr(e, "errno", None),
                          "filename": getattr(e, "filename", None)}
            os.write(w, json.dumps(report, default=str).encode())
            code = 0 if "result" in report else 3
        finally:
            os._exit(code)
    os.close(w)
    chunks = []
    while chunk := os.read(r, 1 << 16):
        chunks.append(chunk)
    os.close(r)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        assert os.WTERMSIG(status) == signal.SIGKILL
        return "killed", [], None
    report = json.loads(b"".join(chunks))
    if "error" in report:
        return "error", report["log"], report
    return "done", report["log"], report["result"]


def _files(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` (relative name → bytes)."""
    if not folder.exists():
        return {}
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _litter_free(folder: Path) -> bool:
    """Nothing in `folder` but files and the user's sub-folder (nothing kingen left)."""
    names = set(os.listdir(folder)) if folder.exists() else set()
    return names == {n.split("/")[0] for n in _files(folder)}


def _as_bytes(files: dict[str, str]) -> dict[str, bytes]:
    return {k: v.encode() for k, v in files.items()}


def _setup(base: Path, old: dict[str, str] | None, user: dict[str, str]) -> Path:
    if base.exists():
        shutil.rmtree(base)
    base.mkdir()
    out = base / "out"
    if old is not None:
        emit.write_files(old, out)
    for name, text in user.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(text)
    return out


SCENARIOS = {  # old set, new set, user files, whether the folder is swapped
    "swap": (OLD, NEW, {}, True),
    "swap-fresh-folder": (None, NEW, {}, True),
    "swap-more-files": (OLD, NEW | _set("new", ("m_f.c",)), {}, True),
    "journal-user-files": (OLD, NEW, USER, False),
    "journal-fewer-files": (OLD, _set("new", ("m.c", "m.h")), {}, False),
}


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_killed_at_every_step_leaves_the_old_or_the_new_set(scenario, tmp_path):
    old, new, user, swapped = SCENARIOS[scenario]
    base = tmp_path / "base"
    before = _as_bytes((old or {}) | user)
    after = _as_bytes((old or {}) | user | new)
    out = _setup(base, old, user)
    ino = out.stat().st_ino if out.exists() else None
    status, log, _ = _fork(lambda: [str(p) for p in emit.write_files(new, out)])
    assert status == "done"
    assert _files(out) == after and sorted(os.listdir(base)) == ["out"]
    assert ("exchange" in log) == swapped
    if ino is not None:
        assert (out.stat().st_ino != ino) == swapped
    outcomes = []
    for k in range(1, len(log) + 1):
        _setup(base, old, user)
        status, _, _ = _fork(lambda: emit.write_files(new, out), kill_at=k)
        assert status == "killed", k
        seen = _files(out)
        if swapped:  # the folder is never mixed, not even before recovery
            assert seen in (before, after), k
        else:
            assert {n: seen.get(n) for n in user} == _as_bytes(user), k
        emit.recover(out)
        seen = _files(out)
        assert seen in (before, after), k
        outcomes.append("new" if seen == after and before != after else "old")
        assert sorted(os.listdir(base)) == (["out"] if out.exists() else []), k  # no litter
        assert _litter_free(out), k
        emit.write_files(new, out)
        assert _files(out) == after and sorted(os.listdir(base)) == ["out"], k
    switch = outcomes.index("new")
    assert outcomes == ["old"] * switch + ["new"] * (len(outcomes) - switch), outcomes
    # killed before the committing call (the exchange, or the journal's rename): old set
    commit = log.index("exchange" if swapped else "replace") + 1
    assert switch == commit, (switch, commit, log)


def test_recovery_killed_at_every_step_still_completes(tmp_path):
    """A journal-mode write killed just after its commit, then the recovery killed at
    each of its steps: the next recovery still ends with the whole new set."""
    base = tmp_path / "base"
    out = _setup(base, OLD, USER)
    _, log, _ = _fork(lambda: emit.write_files(NEW, out))
    commit = log.index("replace") + 1
    after = _as_bytes(OLD | USER | NEW)
    out = _setup(base, OLD, USER)
    assert _fork(lambda: emit.write_files(NEW, out), kill_at=commit + 1)[0] == "killed"
    assert (out / emit.JOURNAL).exists()
    status, rlog, _ = _fork(lambda: emit.recover(out))
    assert status == "done" and rlog.count("replace") == len(NEW)
    assert _files(out) == after
    for j in range(1, len(rlog) + 1):
        _setup(base, OLD, USER)
        assert _fork(lambda: emit.write_files(NEW, out), kill_at=commit + 1)[0] == "killed"
        assert _fork(lambda: emit.recover(out), kill_at=j)[0] == "killed", j
        emit.recover(out)
        assert _files(out) == after, j
        assert _litter_free(out), j


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_an_error_at_every_step_leaves_the_old_or_the_new_set(scenario, tmp_path):
    """OSError instead of a kill: write_files either succeeds with the new set and no
    litter, or raises; after recovery the folder holds one whole set."""
    old, new, user, _ = SCENARIOS[scenario]
    base = tmp_path / "base"
    before = _as_bytes((old or {}) | user)
    after = _as_bytes((old or {}) | user | new)
    out = _setup(base, old, user)
    log: list[str] = []
    with _inject(0, "raise", log):
        emit.write_files(new, out)
    raised = 0
    for k in range(1, len(log) + 1):
        _setup(base, old, user)
        try:
            with _inject(k, "raise", []):
                emit.write_files(new, out)
        except OSError as e:
            assert "injected" in str(e)
            raised += 1
        else:
            assert _files(out) == after and sorted(os.listdir(base)) == ["out"], k
        emit.recover(out)
        assert _files(out) in (before, after), k
        assert _litter_free(out), k
    assert raised > 0


def _tagged(tag: str, i: int) -> dict[str, str]:
    return {n: f"{tag} {i} {n}\n" * 400 for n in ("m.c", "m.h", "m.py")}


def _reader(out: Path, stop: Path) -> dict[str, int]:
    """Read the set through one folder descriptor until `stop` exists; count whole sets,
    mixed sets and reads that found a file gone (the folder was swapped away)."""
    counts = {"whole": 0, "mixed": 0, "gone": 0}
    while not stop.exists():
        try:
            fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
        except FileNotFoundError:
            counts["gone"] += 1
            continue
        try:
            texts = {}
            for n in ("m.c", "m.h", "m.py"):
                f = os.open(n, os.O_RDONLY, dir_fd=fd)
                with os.fdopen(f, "rb") as fh:
                    texts[n] = fh.read().decode()
        except FileNotFoundError:
            counts["gone"] += 1
            continue
        finally:
            os.close(fd)
        tag, i = texts["m.c"].split()[:2]
        counts["whole" if texts == _tagged(tag, int(i)) else "mixed"] += 1
    return counts


@pytest.mark.parametrize("user", [{}, {"main.c": "int main(void) { return 0; }\n"}],
                         ids=["swap", "journal"])
def test_concurrent_writers_end_with_a_whole_set(user, tmp_path):
    """Two processes write different sets into one folder 60 times each while a third
    reads it: both succeed, the last set is whole, and (swap case) no read is mixed."""
    runs = 60
    out = _setup(tmp_path / "base", _tagged("init", 0), user)
    stop = tmp_path / "stop"
    reader = os.fork()
    if reader == 0:
        code = 1
        try:
            counts = _reader(out, stop)
            (tmp_path / "counts.json").write_text(json.dumps(counts))
            code = 0
        finally:
            os._exit(code)
    writers = []
    for tag in "AB":
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                for i in range(runs):
                    emit.write_files(_tagged(tag, i), out)
                code = 0
            finally:
                os._exit(code)
        writers.append(pid)
    statuses = [os.waitpid(pid, 0)[1] for pid in writers]
    stop.touch()
    assert os.waitpid(reader, 0)[1] == 0
    assert statuses == [0, 0]
    final = _files(out)
    assert final in (_as_bytes(_tagged(t, runs - 1) | user) for t in "AB")
    assert sorted(os.listdir(tmp_path / "base")) == ["out"]
    counts = json.loads((tmp_path / "counts.json").read_text())
    if not user:
        assert counts["mixed"] == 0, counts
        assert counts["whole"] > 0, counts


def test_user_files_survive_and_old_litter_goes(tmp_path):
    base = tmp_path / "base"
    out = _setup(base, OLD, USER)
    (out / ".m.c.a1b2c3d4.tmp").write_text("litter of kingen before the swap")
    (out / ".m.h.kingen-0123abcd.tmp").write_text("litter of a killed run")
    (base / ".out.kingen-89abcdef.tmp").mkdir()
    (base / ".out.kingen-89abcdef.tmp" / "m.c").write_text("a killed run's staging")
    (base / ".other.kingen-89abcdef.tmp").mkdir()  # another folder's: not ours
    ino = out.stat().st_ino
    emit.write_files(NEW, out)
    assert _files(out) == _as_bytes(USER | NEW)
    assert out.stat().st_ino == ino  # the folder holds user files: never swapped
    assert sorted(os.listdir(base)) == [".other.kingen-89abcdef.tmp", "out"]


def test_a_file_appearing_during_the_swap_stays(tmp_path, monkeypatch):
    """Someone creates a file in the folder between kingen's look and its swap: the swap
    is undone, the file stays and the set is written in place."""
    out = _setup(tmp_path / "base", OLD, {})
    real = emit._exchange
    calls = []

    def exchange(a: Path, b: Path) -> None:
        if not calls:
            (out / "late.txt").write_text("created meanwhile\n")
        calls.append(a)
        real(a, b)

    monkeypatch.setattr(emit, "_exchange", exchange)
    emit.write_files(NEW, out)
    assert len(calls) == 2
    assert _files(out) == _as_bytes(NEW | {"late.txt": "created meanwhile\n"})
    assert sorted(os.listdir(tmp_path / "base")) == ["out"]


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_permissions_follow_the_umask(umask, tmp_path):
    old = os.umask(umask)
    try:
        fresh = tmp_path / "fresh" / "out"
        emit.write_files(NEW, fresh)
        assert stat.S_IMODE(fresh.stat().st_mode) == 0o777 & ~umask
        swapped = _setup(tmp_path / "s", OLD, {})
        swapped.chmod(0o750)
        emit.write_files(NEW, swapped)
        assert stat.S_IMODE(swapped.stat().st_mode) == 0o750  # the folder's own mode
        journal = _setup(tmp_path / "j", OLD, {"main.c": "x\n"})
        emit.write_files(NEW, journal)
        for folder in (fresh, swapped, journal):
            for name in NEW:
                assert stat.S_IMODE((folder / name).stat().st_mode) == 0o666 & ~umask
    finally:
        os.umask(old)


def test_files_are_plain_and_byte_identical(tmp_path):
    files = {"r.c": "a\nb\r\nc ü\n", "r.py": ""}
    written = emit.write_files(files, tmp_path / "out")
    assert written == [tmp_path / "out" / "r.c", tmp_path / "out" / "r.py"]
    for p in written:
        assert p.is_file() and not p.is_symlink()
        assert p.read_bytes() == files[p.name].encode("utf-8")
    assert not (tmp_path / "out").is_symlink()


def test_the_current_directory_is_not_swapped(tmp_path, monkeypatch):
    out = _setup(tmp_path / "base", OLD, {})
    ino = out.stat().st_ino
    monkeypatch.chdir(out)
    emit.write_files(NEW, ".")
    assert out.stat().st_ino == ino and os.stat(".").st_ino == ino
    assert _files(out) == _as_bytes(NEW)


def test_a_symlinked_folder_stays_a_symlink(tmp_path):
    out = _setup(tmp_path / "base", OLD, {})
    link = tmp_path / "link"
    link.symlink_to(out)
    written = emit.write_files(NEW, link)
    assert link.is_symlink() and written[0] == link / "m.c"
    assert _files(out) == _as_bytes(NEW)


@contextlib.contextmanager
def _holding_lock(folder: Path) -> Iterator[int]:
    """Hold the writers' lock of `folder` (its descriptor: a forked child must close it,
    since a flock belongs to the open file, which fork shares)."""
    fd = os.open(folder.parent, os.O_RDONLY | os.O_DIRECTORY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        yield fd
    finally:
        os.close(fd)


def test_a_second_writer_gives_up_with_a_clear_message(tmp_path, monkeypatch, capsys):
    out = _setup(tmp_path / "base", OLD, {})
    monkeypatch.setattr(emit, "LOCK_TIMEOUT", 0.05)
    with _holding_lock(out):
        with pytest.raises(KingenError, match="another kingen has been writing"):
            emit.write_files(NEW, out)
        model = ROOT / "models" / "planar1r.yaml"
        assert main([str(model), "--lang", "python", "--out", str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith(f"kingen: {out}: error: cannot write output: another kingen")
    assert _files(out) == _as_bytes(OLD)
    assert sorted(os.listdir(tmp_path / "base")) == ["out"]  # the lock is no file


def test_a_second_writer_waits_for_the_first(tmp_path):
    out = _setup(tmp_path / "base", OLD, {})
    with _holding_lock(out) as lock:
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                os.close(lock)
                emit.write_files(NEW, out)
                code = 0
            finally:
                os._exit(code)
        time.sleep(0.3)  # give the child time to reach the lock (it must wait there)
        assert _files(out) == _as_bytes(OLD)
        assert os.waitpid(pid, os.WNOHANG) == (0, 0)  # still waiting
    assert os.waitpid(pid, 0)[1] == 0
    assert _files(out) == _as_bytes(NEW)


def _as_nobody(fn: Callable[[], object]) -> tuple[str, list[str], object]:
    def run():
        if os.geteuid() == 0:
            nobody = pwd.getpwnam("nobody")
            os.setgroups([])
            os.setgid(nobody.pw_gid)
            os.setuid(nobody.pw_uid)
        return fn()
    return _fork(run)


def test_an_unwritable_folder_is_a_clean_error():
    """The folder is read-only but its parent is writable (so a swap could replace it):
    write_files raises PermissionError naming the folder's file, and nothing changes."""
    top = Path(tempfile.mkdtemp(prefix="kingen-ro-"))  # not under pytest's 0700 folders
    try:
        top.chmod(0o755)
        base, out = top / "base", top / "base" / "out"
        _setup(base, OLD, {})
        if os.geteuid() == 0:
            nobody = pwd.getpwnam("nobody")
            for p in (base, out, *out.iterdir()):
                os.chown(p, nobody.pw_uid, nobody.pw_gid)
        out.chmod(0o555)
        status, _, report = _as_nobody(lambda: emit.write_files(NEW, out))
        assert status == "error" and report["errno"] == errno.EACCES, report
        assert report["filename"].startswith(str(out) + "/")
        assert _files(out) == _as_bytes(OLD) and sorted(os.listdir(base)) == ["out"]
        # nobody may not read the checkout (a clone under a 0700 folder): the model is
        # copied beside the output, and a first run as ourselves loads every module and
        # template this process needs, so the run as nobody reads nothing else from it
        model = str(shutil.copy(ROOT / "models" / "planar1r.yaml", top / "planar1r.yaml"))
        with contextlib.redirect_stderr(io.StringIO()) as err:
            assert main([model, "--lang", "python", "--out", str(top / "warm")]) == 0, \
                err.getvalue()

        def cli() -> tuple[int, str]:
            with contextlib.redirect_stderr(io.StringIO()) as err:
                code = main([model, "--lang", "python", "--out", str(out)])
            return code, err.getvalue()
        status, _, (code, err) = _as_nobody(cli)
        assert status == "done" and code == 2, err
        assert err.splitlines()[-1].startswith(f"kingen: {out}: error: cannot write output: "
                                  "Permission denied: "), err
        assert _files(out) == _as_bytes(OLD) and sorted(os.listdir(base)) == ["out"]
    finally:
        for p in top.rglob("*"):
            if p.is_dir():
                p.chmod(0o755)
        shutil.rmtree(top)


def test_names_that_are_not_plain_file_names_are_refused(tmp_path):
    for bad in ("a/b.c", "..", "", emit.JOURNAL, ".m.c.kingen-0123abcd.tmp"):
        with pytest.raises(ValueError):
            emit.write_files({bad: "x"}, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_write_atomic_removes_its_litter_and_waits_its_turn(tmp_path, monkeypatch):
    target = tmp_path / "arm.yaml"
    (tmp_path / ".arm.yaml.k3j_9zq1.tmp").write_text("a killed run's")
    keep = {".other.yaml.k3j_9zq1.tmp": "another file's", ".arm.yaml.swp": "editor"}
    for name, text in keep.items():
        (tmp_path / name).write_text(text)
    writers.write_atomic(str(target), "kingen: 1\n")
    assert _files(tmp_path) == _as_bytes(keep | {"arm.yaml": "kingen: 1\n"})
    monkeypatch.setattr(writers, "LOCK_TIMEOUT", 0.05)
    with _holding_lock(target):
        with pytest.raises(ModelError, match="another kingen has been writing"):
            writers.write_atomic(str(target), "kingen: 2\n")
    assert target.read_text() == "kingen: 1\n"
    with pytest.raises(ModelError, match="No such file or directory"):
        writers.write_atomic(str(tmp_path / "missing" / "arm.yaml"), "x")


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to give the folder another group")
def test_a_swapped_folder_keeps_its_group_and_set_gid(tmp_path):
    out = _setup(tmp_path / "base", OLD, {})
    group = pwd.getpwnam("nobody").pw_gid
    os.chown(out, -1, group)
    out.chmod(0o2775)
    ino = out.stat().st_ino
    emit.write_files(NEW, out)
    st = out.stat()
    assert st.st_ino != ino  # swapped
    assert (st.st_gid, stat.S_IMODE(st.st_mode)) == (group, 0o2775)
    assert _files(out) == _as_bytes(NEW)


def test_names_differing_only_in_case_are_refused_in_one_folder(tmp_path, capsys):
    """`arm` and `ARM` share ARM_KINGEN_H and ARM_DOF: the second is refused, naming the
    first, and nothing of it is written (issue 14, item 5)."""
    model = "kingen: 1\nname: {}\nets: Rz(q1) Tx(1) Rz(q2) Tx(1)\n"
    for name in ("arm", "ARM"):
        (tmp_path / f"{name}_m.yaml").write_text(model.format(name))
    out = tmp_path / "out"
    assert main([str(tmp_path / "arm_m.yaml"), "--lang", "c", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    capsys.readouterr()
    assert main([str(tmp_path / "ARM_m.yaml"), "--lang", "c", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "arm.c is already in the folder and differs from ARM.c only in case" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # into a folder of its own it is fine
    assert main([str(tmp_path / "ARM_m.yaml"), "--lang", "c", "--out",
                     str(tmp_path / "other")]) == 0
