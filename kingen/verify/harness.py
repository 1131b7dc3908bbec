"""One harness for generated code: build the C with cffi, import the Python, call them.

Checks, tests and benchmarks all load generated code through here. `compile_c` builds
one C file set (double `<name>.c` or float `<name>_f.c`) as a cffi extension; `call`
evaluates a compiled function at every row of its inputs.
"""

from __future__ import annotations

import ctypes.util
import hashlib
import importlib.util
import os
import platform
import re
import secrets
import shutil
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cffi
import numpy as np

from ..codegen.backends import BACKENDS
from ..model.errors import CheckError
from ..model.values import Robot


def _unique_name(prefix: str, text: str) -> str:
    return f"{prefix}_{hashlib.sha256(text.encode()).hexdigest()[:12]}"


def cdef_from_header(header: str) -> str:
    """The generated header as cffi declarations: comments, the C++ guards and
    preprocessor lines dropped, integer macros (``PUMA560_DOF``) replaced by their
    values."""
    macros = dict(re.findall(r"^#define\s+(\w+)\s+(\d+)\s*$", header, flags=re.M))
    text = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
    # the C++ guards (extern "C" { … }) are not C
    text = re.sub(r"^#ifdef __cplusplus\n.*?^#endif\n", "", text, flags=re.M | re.S)
    text = "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))
    for name, value in macros.items():
        text = re.sub(rf"\b{name}\b", value, text)
    return text


# How the batch C (`<name>_batch.c`, `kingen --batch`) is built to be vectorised with gcc:
# omp-simd loops, math functions without errno (sqrt an instruction), no FP traps (so the
# conditional expressions become blends). None of them changes a computed value.
VECTOR_FLAGS = ["-O3", "-fopenmp-simd", "-fno-math-errno", "-fno-trapping-math"]


def vector_flags() -> list[str]:
    """`VECTOR_FLAGS`, and -mavx2 -mfma when this x86-64 CPU has them (4-wide vectors;
    else gcc uses SSE2's 2-wide ones)."""
    flags = list(VECTOR_FLAGS)
    if platform.machine() in ("x86_64", "AMD64"):
        try:
            cpu = Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace")
        except OSError:
            cpu = ""
        have = set(re.findall(r"\w+", cpu.split("\nflags", 1)[-1].split("\n", 1)[0]))
        if {"avx2", "fma"} <= have:
            flags += ["-mavx2", "-mfma"]
    return flags


def math_libraries() -> list[str]:
    """libm, and glibc's libmvec (the vector sin, cos, atan2, ...) where it exists."""
    return (["mvec"] if ctypes.util.find_library("mvec") else []) + ["m"]


def build_module(modname: str, cdef: str, include: str, sources: list[Path],
                 include_dirs: list[Path], flags: list[str], tmpdir: Path,
                 libraries: list[str]) -> Path:
    """cffi's out-of-line API mode: compile `sources` into the extension module `modname`
    (a dotted name puts it in that package folder under `tmpdir`); the .so's path."""
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    ffi.set_source(modname, include, sources=[str(s) for s in sources],
                   include_dirs=[str(d) for d in include_dirs], extra_compile_args=flags,
                   libraries=libraries)
    return Path(ffi.compile(tmpdir=str(tmpdir), verbose=False))


_BUILDS: dict[str, tuple] = {}  # (ffi, lib) of each build in this process, by content


def _flags(batch: bool) -> list[str]:
    # -g0 after Python's own CFLAGS (-g -O3 -Wall …, which setuptools passes first):
    # debug information is not checked and cost a third of each compile (Puma: 1.9 ->
    # 1.4 s); the object code is the same (gcc: -g never changes code generation)
    return ["-std=c99", *(vector_flags() if batch else ["-O2"]), "-g0"]


def _key(files: dict[str, str], stems: list[str], flags: list[str]) -> tuple[str, str]:
    """The module name and the `_BUILDS` key of `stems` built with `flags`."""
    modname = _unique_name(f"_kingen_{stems[0]}", "".join(files[f"{s}.c"] for s in stems))
    key = _unique_name(modname, "\0".join([*(files[f"{s}.{x}"] for s in stems
                                              for x in ("h", "c")), *flags]))
    return modname, key


def _shared_blocks_once(headers: list[str]) -> list[str]:
    """The headers with each guarded block that an earlier one defines (``#ifndef
    KINGEN_IK_STATUS`` … ``#endif /* KINGEN_IK_STATUS */``: the declarations every
    generated header shares) left out, so that their declarations read as one cdef."""
    seen: set[str] = set()
    out = []
    for text in headers:
        for guard in re.findall(r"^#ifndef (\w+)\n#define \1\n", text, flags=re.M):
            block = re.compile(rf"^#ifndef {guard}\n#define {guard}\n.*?^#endif /\* {guard} \*/\n",
                               flags=re.M | re.S)
            if guard in seen:
                text = block.sub("", text)
            elif block.search(text):
                seen.add(guard)
        out.append(text)
    return out


def _load(modname: str, so: Path) -> tuple:
    spec = importlib.util.spec_from_file_location(modname, so)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def compile_c(files: dict[str, str], name: str, workdir: Path, batch: bool = False):
    """Build `<name>.c` (with `<name>.h`) from `files` as a cffi extension in `workdir`;
    returns its (ffi, lib). `batch`: with `<name>_batch.c`, built with `vector_flags()`.
    A compiler failure is a `CheckError` (exit status 1)."""
    src_dir = workdir / "src"
    src_dir.mkdir(parents=True, exist_ok=True)
    stems = [name, f"{name}_batch"] if batch else [name]
    flags = _flags(batch)
    for stem in stems:
        for fname in (f"{stem}.h", f"{stem}.c"):
            (src_dir / fname).write_text(files[fname], encoding="utf-8")
    modname, key = _key(files, stems, flags)
    if key in _BUILDS:  # the same sources with the same flags: built once per process
        return _BUILDS[key]
    cdef = "\n".join(cdef_from_header(files[f"{stem}.h"]) for stem in stems)
    try:
        so = build_module(modname, cdef, f'#include "{stems[-1]}.h"',
                          [src_dir / f"{s}.c" for s in stems], [src_dir], flags,
                          workdir / "build", math_libraries() if batch else ["m"])
    except Exception as e:  # a compiler failure is a check failure, reported as such
        raise CheckError(f"generated C for {name} did not compile: {e}") from None
    _BUILDS[key] = _load(modname, so)
    return _BUILDS[key]


def compile_together(files: dict[str, str], names: list[str], workdir: Path) -> None:
    """Build the C files `names` (`<name>.c` with `<name>.h` each, e.g. the double and the
    float C of one model) as one cffi extension, so that `compile_c` of each returns it
    from then on: one wrapper to compile and link instead of one per file (0.5 s of a
    Puma check). Each source is compiled as `compile_c` compiles it, on its own with
    the same flags; only the wrapper is shared. If that build fails, nothing is kept,
    and `compile_c` reports the file that does not compile."""
    flags = _flags(False)
    keys = [_key(files, [n], flags)[1] for n in names]
    if all(k in _BUILDS for k in keys):
        return
    src_dir = workdir / "src"
    src_dir.mkdir(parents=True, exist_ok=True)
    for n in names:
        for fname in (f"{n}.h", f"{n}.c"):
            (src_dir / fname).write_text(files[fname], encoding="utf-8")
    headers = _shared_blocks_once([files[f"{n}.h"] for n in names])
    cdef = "\n".join(cdef_from_header(h) for h in headers)
    modname = _key(files, names, flags)[0]
    include = "\n".join(f'#include "{n}.h"' for n in names)
    try:
        so = build_module(modname, cdef, include, [src_dir / f"{n}.c" for n in names],
                          [src_dir], flags, workdir / "build", ["m"])
    except Exception:  # noqa: BLE001 - compile_c builds them one by one and says which
        return
    both = _load(modname, so)
    for k in keys:
        _BUILDS[k] = both


def build_package(files: dict[str, str], name: str, outdir: Path) -> Path:
    """Build the compiled module of `kingen --lang cext` as the package `<name>_cext/` in
    `outdir`: the double C, its batch C and `__init__.py` from `files` (`<name>_cext.py`),
    and the cffi extension `_lib` built from them with `vector_flags()` (its build files
    stay in the package). Built beside the target and renamed into place, replacing an
    earlier build; the package's path. A compiler failure is a `CheckError`."""
    pkg = f"{name}_cext"
    outdir.mkdir(parents=True, exist_ok=True)
    stage = outdir / f".{pkg}.kingen-{secrets.token_hex(4)}.tmp"
    src = stage / pkg
    src.mkdir(parents=True)
    try:
        stems = [name, f"{name}_batch"]
        for stem in stems:
            for fname in (f"{stem}.h", f"{stem}.c"):
                (src / fname).write_text(files[fname], encoding="utf-8")
        (src / "__init__.py").write_text(files[f"{pkg}.py"], encoding="utf-8")
        cdef = "\n".join(cdef_from_header(files[f"{stem}.h"]) for stem in stems)
        try:
            build_module(f"{pkg}._lib", cdef, f'#include "{name}_batch.h"',
                         [src / f"{s}.c" for s in stems], [src],
                         ["-std=c99", *vector_flags()], stage, math_libraries())
        except Exception as e:
            raise CheckError(f"the compiled module {pkg} did not build: {e}") from None
        for leftover in stage.iterdir():  # cffi's object files, outside the package
            if leftover.name != pkg:
                shutil.rmtree(leftover) if leftover.is_dir() else leftover.unlink()
        final = outdir / pkg
        old = outdir / f".{pkg}.kingen-{secrets.token_hex(4)}.old"
        if final.exists():
            os.rename(final, old)
        os.rename(src, final)
        if old.exists():
            shutil.rmtree(old)
        return final
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def import_package(path: Path):
    """Import the package at `path` (a `build_package` result) under a unique name,
    without touching sys.path."""
    init = path / "__init__.py"
    modname = _unique_name(f"_kingen_cext_{path.name}", init.read_text(encoding="utf-8"))
    spec = importlib.util.spec_from_file_location(modname, init,
                                                  submodule_search_locations=[str(path)])
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    return module


def import_python(files: dict[str, str], name: str, workdir: Path):
    """Import the generated `<name>.py` from `workdir` without touching sys.path."""
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / f"{name}.py"
    path.write_text(files[f"{name}.py"], encoding="utf-8")
    modname = _unique_name(f"_kingen_py_{name}", files[f"{name}.py"])
    spec = importlib.util.spec_from_file_location(modname, path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    return module


@dataclass
class Built:
    """Generated code, loaded: cffi `ffi`/`lib` for C (double, or float with `real`
    "float"), the Python module; `solution` is the closed-form IK it was made from."""

    robot: Robot
    ffi: object = None
    lib: object = None
    py: object = None
    real: str = "double"
    solution: object = None

    @property
    def prefix(self) -> str:
        """The C function prefix: `<name>_` (double) or `<name>_f_` (float)."""
        return BACKENDS[("c", self.real)].stem(self.robot) + "_"


def build(robot: Robot, files: dict[str, str], workdir: Path, solution=None) -> Built:
    """Compile and import the double-precision C and the Python that `files` holds."""
    built = Built(robot, solution=solution)
    stem = BACKENDS[("c", "double")].stem(robot)
    if f"{stem}.c" in files:
        single = BACKENDS[("c", "float")].stem(robot)
        if f"{single}.c" in files:  # the float C's check builds from the same extension
            compile_together(files, [stem, single], workdir / "c")
        built.ffi, built.lib = compile_c(files, stem, workdir / "c")
    if f"{robot.name}.py" in files:
        built.py = import_python(files, robot.name, workdir / "py")
    return built


def call(built: Built, fname: str, inputs: Sequence[np.ndarray],
         outputs: Sequence[tuple[int, ...]], extra: Sequence[int] = ()
         ) -> tuple[list[np.ndarray], np.ndarray]:
    """Call the compiled `<prefix><fname>(in..., extra..., out...)` for every row k of the
    `inputs` (each (M, size)); returns the outputs, each (M, *shape), and the return
    values (M,) (zeros for a void function)."""
    ffi, lib = built.ffi, built.lib
    ctype = "float" if built.real == "float" else "double"
    dtype = np.float32 if built.real == "float" else np.float64
    fn = getattr(lib, built.prefix + fname)
    m = len(inputs[0])
    ins = [np.ascontiguousarray(np.asarray(x, dtype=float).reshape(m, -1), dtype=dtype)
           for x in inputs]
    # each call reads its row of the inputs in place (the parameters are const)
    starts = [ffi.cast(f"{ctype} *", ffi.from_buffer(x)) for x in ins]
    widths = [x.shape[1] for x in ins]
    out_bufs = [ffi.new(f"{ctype}[]", int(np.prod(s))) for s in outputs]
    # cast to the declared parameter types (e.g. double (*)[6] for q[8][6])
    types = ffi.typeof(fn).args[len(ins) + len(extra):]
    out_args = [ffi.cast(ty, b) for ty, b in zip(types, out_bufs, strict=True)]
    outs = [np.empty((m, *s)) for s in outputs]
    views = [np.frombuffer(ffi.buffer(b), dtype=dtype).reshape(o.shape[1:])
             for o, b in zip(outs, out_bufs, strict=True)]
    rets = np.zeros(m)
    for k in range(m):
        r = fn(*[p + k * w for p, w in zip(starts, widths, strict=True)], *extra, *out_args)
        rets[k] = 0 if r is None else r
        for o, v in zip(outs, views, strict=True):
            o[k] = v
    return outs, rets
