"""Build kingen's generated C for emulated Cortex-M boards, run it under QEMU and read
back its results; also the generated header's function list (shared with the sanitizer
test) and the code-size / stack-use figures of `report.py`.

Used by tests/test_firmware.py and tests/firmware/report.py; needs only kingen and the
toolchain (Debian: `apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi
qemu-system-arm`).
"""

from __future__ import annotations

import functools
import math
import re
import shutil
import struct
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import kingen
from kingen.codegen import emit
from kingen.model import Robot
from kingen.verify import reference

HERE = Path(__file__).resolve().parent
APT_PACKAGES = ["gcc-arm-none-eabi", "libnewlib-arm-none-eabi", "qemu-system-arm"]
APT_LINE = "apt-get install -y " + " ".join(APT_PACKAGES)
TOOLS = ["arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "qemu-system-arm"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wconversion",
          "-Wdouble-promotion", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Werror"]
# Target vs host (newlib vs glibc libm differ in the last bits), max abs difference.
TOLERANCE = {"double": 1e-12, "float": 1e-4}
QEMU_TIMEOUT = 120


@dataclass(frozen=True)
class Target:
    name: str
    cpu: tuple[str, ...]
    machine: str
    ldscript: str
    doc: str


TARGETS = {
    "cortex-m4f": Target("cortex-m4f", ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                                        "-mfpu=fpv4-sp-d16"), "mps2-an386", "mps2-an386.ld",
                         "Cortex-M4F, single-precision FPU (double in software)"),
    "cortex-m7": Target("cortex-m7", ("-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard",
                                      "-mfpu=fpv5-d16"), "mps2-an500", "mps2-an500.ld",
                        "Cortex-M7, double-precision FPU"),
}


def missing_tools() -> list[str]:
    return [t for t in TOOLS if shutil.which(t) is None]


def require_tools() -> None:
    missing = missing_tools()
    assert not missing, (f"{', '.join(missing)} required for the firmware tests "
                         f"(.ci/run installs them: {APT_LINE})")


# --- the generated header -----------------------------------------------------------

@dataclass(frozen=True)
class Param:
    ctype: str            # "double", "unsigned", "kg_ik_options", ...
    name: str
    dims: tuple[int, ...]  # array dimensions ((): a scalar or a pointer)
    const: bool
    pointer: bool


@dataclass(frozen=True)
class CFunction:
    name: str             # without the model prefix: "fkine", "ikine_config", ...
    symbol: str           # "puma560_fkine"
    ret: str
    params: tuple[Param, ...]


@dataclass
class Header:
    model: str
    macros: dict[str, int]
    functions: dict[str, CFunction] = field(default_factory=dict)

    @property
    def dof(self) -> int:
        return self.macros[f"{self.model.upper()}_DOF"]

    @property
    def nsol(self) -> int | None:
        return self.macros.get(f"{self.model.upper()}_NSOL")


_PARAM = re.compile(r"^(const\s+)?(\w+)\s*(\*)?\s*(\w+)((?:\[\w+\])*)$")


def parse_header(model: str, text: str) -> Header:
    """The functions a generated header declares, with their parameters."""
    macros = {k: int(v) for k, v in re.findall(r"^#define\s+(\w+)\s+(\d+)\s*$", text, re.M)}
    header = Header(model, macros)
    body = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for ret, symbol, args in re.findall(rf"^(\w+)\s+({re.escape(model)}_\w+)\((.*?)\);",
                                        body, flags=re.M):
        params = []
        for arg in (a.strip() for a in args.split(",")):
            if arg == "void":
                continue
            m = _PARAM.match(arg)
            assert m, f"cannot parse parameter {arg!r} of {symbol}"
            dims = tuple(macros[d] if d in macros else int(d)
                         for d in re.findall(r"\[(\w+)\]", m.group(5)))
            params.append(Param(m.group(2), m.group(4), dims, bool(m.group(1)),
                                bool(m.group(3))))
        name = symbol[len(model) + 1:]
        header.functions[name] = CFunction(name, symbol, ret, tuple(params))
    return header


def q_functions(header: Header, real: str = "double") -> list[CFunction]:
    """Functions of the joint coordinates only: `f(const real q[DOF], real out...)`,
    returning void or a real (fkine, jacob0, jacobe, fkine_jacob0, manipulability...)."""
    out = []
    for fn in header.functions.values():
        p = fn.params
        if (fn.ret in ("void", real) and p and p[0].const and p[0].ctype == real
                and p[0].dims == (header.dof,) and p[0].name == "q"
                and all(x.ctype == real and not x.const and len(x.dims) == 1 for x in p[1:])
                and (fn.ret == real or len(p) > 1)):
            out.append(fn)
    return out


def q_function_outputs(fn: CFunction, real: str = "double") -> int:
    return sum(p.dims[0] for p in fn.params[1:]) + (1 if fn.ret == real else 0)


def q_wrapper(fn: CFunction, real: str = "double", prefix: str = "kg_fn_") -> str:
    """`static void kg_fn_<name>(const kg_real *q, kg_real *out)`: all outputs into out."""
    args, offset = ["q"], 0
    for p in fn.params[1:]:
        args.append(f"out + {offset}" if offset else "out")
        offset += p.dims[0]
    call = f"{fn.symbol}({', '.join(args)})"
    stmt = f"out[{offset}] = {call};" if fn.ret == real else f"{call};"
    return f"static void {prefix}{fn.name}(const kg_real *q, kg_real *out) {{ {stmt} }}\n"


def ik_target_size(header: Header) -> int | None:
    fn = header.functions.get("ikine")
    return None if fn is None else fn.params[0].dims[0]


# --- inputs ---------------------------------------------------------------------------

def c_literal(x: float, real: str = "double") -> str:
    """An exact C99 literal of x (hexadecimal floating constant)."""
    if math.isnan(x):
        return f"(({real})NAN)"
    if math.isinf(x):
        return f"(({real})INFINITY)" if x > 0 else f"(-({real})INFINITY)"
    if real == "float":
        x = float(np.float32(x))
        return float(x).hex() + "f"
    return float(x).hex()


def c_array(name: str, rows: np.ndarray, real: str = "double") -> str:
    rows = np.atleast_2d(rows)
    body = ",\n".join("    {" + ", ".join(c_literal(v, real) for v in r) + "}" for r in rows)
    return f"static const kg_real {name}[{rows.shape[0]}][{rows.shape[1]}] = {{\n{body}\n}};\n"


def pose_to_target(robot: Robot, T: np.ndarray, size: int) -> np.ndarray:
    """The IK's input for poses T (M, r, r): the flat pose, or the position p[size]."""
    r = T.shape[-1]
    if size == r * r:
        return T.reshape(len(T), -1)
    return T[:, :size, r - 1]


@dataclass
class Cases:
    """The fixed inputs of a firmware run."""

    Q: np.ndarray                      # (M, DOF) joint configurations
    targets: np.ndarray | None = None  # (K, target size) IK inputs
    kinds: list[str] = field(default_factory=list)  # per target: reachable/unreachable/...
    num_targets: np.ndarray | None = None  # reachable targets for the numerical IK


def make_cases(robot: Robot, header: Header, seed: int = 7, count: int = 12,
               num_count: int = 2) -> Cases:
    rng = np.random.default_rng(seed)
    lim = np.array(robot.joint_limits(), dtype=float)
    rand = rng.uniform(lim[:, 0], lim[:, 1], size=(count, robot.n))
    named = [robot.config_values(c) for c in robot.configs]
    Q = np.vstack([np.zeros((1, robot.n)), *([np.array(named)] if named else []), rand,
                   lim[:, 0], lim[:, 1]])
    cases = Cases(Q)
    size = ik_target_size(header)
    if size is not None:
        poses = reference.fkine(robot, np.vstack([*([np.array(named)] if named else []),
                                                  rand]))
        good = pose_to_target(robot, poses, size)
        far = good[:1].copy()
        r = robot.pose_shape[0]
        pos = slice(0, size) if size < r * r else [r * i + r - 1 for i in range(r - 1)]
        far[0, pos] = 10.0 * np.sign(far[0, pos] + 0.5)   # far outside any arm's reach
        nan = good[:1].copy()
        nan[0, 0] = math.nan
        rows = [good, far, nan]
        cases.kinds = ["reachable"] * len(good) + ["unreachable", "nan"]
        if size == r * r:
            skew = good[:1].copy()
            skew[0, 0] *= 1.01                          # rotation not orthonormal
            rows.append(skew)
            cases.kinds.append("not-orthonormal")
        cases.targets = np.vstack(rows)
        if "ikine_num" in header.functions and num_count:
            cases.num_targets = reference.fkine(robot, rand[:num_count]).reshape(num_count, -1)
    elif "ikine_num" in header.functions and num_count:
        cases.num_targets = reference.fkine(robot, rand[:num_count]).reshape(num_count, -1)
    return cases


def cases_header(robot: Robot, header: Header, cases: Cases, real: str = "double") -> str:
    """kg_cases.h: the model-specific part of harness.c."""
    name = header.model
    qfns = q_functions(header, real)
    out = [f"/* Inputs and wrappers of the firmware harness for {name} (written by "
           "tests/firmware/fwbuild.py). */\n",
           "#include <math.h>\n\n", f'#include "{name}.h"\n\n',
           f'#define KG_MODEL "{name}"\n', f"#define KG_NQ {header.dof}\n",
           f"#define KG_NQCASE {len(cases.Q)}\n", c_array("kg_qcases", cases.Q, real), "\n"]
    out += [q_wrapper(fn, real) for fn in qfns]
    out.append(f"#define KG_NQFN {len(qfns)}\n")
    out.append(f"#define KG_QFN_MAXOUT {max(q_function_outputs(f, real) for f in qfns)}\n")
    out.append("static const struct kg_qfn kg_qfns[KG_NQFN] = {\n" + "".join(
        f'    {{"{fn.name}", kg_fn_{fn.name}, {q_function_outputs(fn, real)}}},\n'
        for fn in qfns) + "};\n\n")
    if cases.targets is not None:
        nt = cases.targets.shape[1]
        out += [f"#define KG_HAVE_IKINE 1\n#define KG_NSOL {header.nsol}\n",
                f"#define KG_NTARGET {len(cases.targets)}\n",
                c_array("kg_targets", cases.targets, real),
                f"static int kg_target_valid(const kg_real t[{nt}]) "
                f"{{ return {name}_target_valid(t); }}\n",
                "static int kg_ikine(const kg_real *t, kg_real *q) "
                f"{{ return {name}_ikine(t, (kg_real (*)[KG_NQ])q); }}\n",
                "static int kg_ikine_config(const kg_real *t, unsigned c, kg_real *q) "
                f"{{ return {name}_ikine_config(t, c, q); }}\n\n"]
    else:
        out.append("#define KG_HAVE_IKINE 0\n")
    if cases.num_targets is not None:
        out += ["#define KG_HAVE_IKINE_NUM 1\n",
                f"#define KG_NNUMTARGET {len(cases.num_targets)}\n",
                c_array("kg_numtargets", cases.num_targets, real),
                "/* From q0 = 0 (NULL) with the default options (NULL). */\n",
                "static int kg_ikine_num(const kg_real *t, kg_real *q, kg_real *res) "
                f"{{ return {name}_ikine_num(t, 0, 0, q, res); }}\n"]
    else:
        out.append("#define KG_HAVE_IKINE_NUM 0\n")
    return "".join(out)


# --- build and run --------------------------------------------------------------------

def c_name(robot: Robot, real: str = "double") -> str:
    """The generated C's prefix: `puma560` (double), `puma560_f` (float)."""
    return robot.name if real == "double" else f"{robot.name}_f"


def render_c(robot: Robot, real: str = "double") -> dict[str, str]:
    """The generated C (fresh from the model), in double or float."""
    if real == "double":
        return kingen.generate(robot, ["c"])
    return kingen.generate(robot, ["c"], reals=[real])  # the single-precision emitter


@functools.cache
def load_and_render(model_path: str, real: str = "double") -> tuple[Robot, dict[str, str]]:
    """The model and its freshly generated C, once per process (shared by the tests)."""
    robot = kingen.load(model_path)
    return robot, render_c(robot, real)


@dataclass
class Build:
    robot: Robot
    target: Target
    real: str
    workdir: Path
    elf: Path
    obj: Path          # the generated code alone, for sizes
    su: Path           # its -fstack-usage output
    ci: Path           # its -fcallgraph-info=su output
    header: Header
    cases: Cases


def run_checked(cmd: list[str], cwd: Path) -> subprocess.CompletedProcess:
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    return r


def build(robot: Robot, files: dict[str, str], target: Target, workdir: Path,
          real: str = "double", cases: Cases | None = None,
          exit_status: int | None = None, opt: str = "-O2") -> Build:
    """Cross-compile the generated C with harness.c, startup.c and semihost.c for
    `target` (strict warnings, -Werror) and link it with newlib's libm."""
    workdir.mkdir(parents=True, exist_ok=True)
    emit.write_files({k: v for k, v in files.items() if k.endswith((".c", ".h"))}, workdir)
    name = c_name(robot, real)
    header = parse_header(name, files[f"{name}.h"])
    cases = cases if cases is not None else make_cases(robot, header)
    (workdir / "kg_cases.h").write_text(cases_header(robot, header, cases, real))
    gcc = "arm-none-eabi-gcc"
    flags = [*target.cpu, *STRICT, opt, "-ffunction-sections", "-fdata-sections",
             f"-DKG_REAL={real}", f"-I{workdir}", f"-I{HERE}"]
    if exit_status is not None:
        flags.append(f"-DKG_EXIT_STATUS={exit_status}")
    model_c = workdir / f"{name}.c"
    obj = workdir / f"{name}.o"
    run_checked([gcc, *flags, "-fstack-usage", "-fcallgraph-info=su", "-c", str(model_c), "-o",
          str(obj)], workdir)
    objs = [obj]
    for src in ("harness.c", "startup.c", "semihost.c"):
        o = workdir / (Path(src).stem + ".o")
        run_checked([gcc, *flags, "-c", str(HERE / src), "-o", str(o)], workdir)
        objs.append(o)
    elf = workdir / f"{name}-{target.name}.elf"
    run_checked([gcc, *target.cpu, "-nostartfiles", "-Wl,--gc-sections", f"-L{HERE}",
          f"-T{HERE / target.ldscript}", "-Wl,-Map=" + str(elf.with_suffix(".map")),
          *map(str, objs), "-lm", "-lc", "-lgcc", "-lnosys", "-o", str(elf)], workdir)
    return Build(robot, target, real, workdir, elf, obj, obj.with_suffix(".su"),
                 obj.with_suffix(".ci"), header, cases)


def run_qemu(elf: Path, target: Target, timeout: float = QEMU_TIMEOUT
             ) -> subprocess.CompletedProcess:
    return subprocess.run(["qemu-system-arm", "-M", target.machine, "-nographic",
                           "-monitor", "none", "-serial", "none",
                           "-semihosting-config", "enable=on,target=native",
                           "-kernel", str(elf)],
                          stdin=subprocess.DEVNULL, capture_output=True, text=True,
                          timeout=timeout)


def decode(word: str, real: str = "double") -> float:
    if real == "float":
        return struct.unpack(">f", bytes.fromhex(word))[0]
    return struct.unpack(">d", bytes.fromhex(word))[0]


@dataclass
class Output:
    """What the harness printed, decoded."""

    model: str = ""
    real_size: int = 0
    startup: str = ""
    q: dict[str, np.ndarray] = field(default_factory=dict)        # name -> (cases, nout)
    target_valid: dict[int, int] = field(default_factory=dict)
    ik: dict[int, tuple[int, np.ndarray]] = field(default_factory=dict)  # case -> n, q
    ikc: dict[tuple[int, int], tuple[int, np.ndarray]] = field(default_factory=dict)
    ikn: dict[int, tuple[int, np.ndarray, float]] = field(default_factory=dict)
    stack: dict[str, int] = field(default_factory=dict)   # measured, libm included
    complete: bool = False


def parse_output(text: str, real: str = "double") -> Output:
    out = Output()
    q: dict[str, dict[int, list[float]]] = {}
    for line in text.splitlines():
        f = line.split()
        if not f:
            continue
        tag = f[0]
        if tag == "BEGIN":
            out.model, out.real_size = f[1], int(f[2])
        elif tag == "STARTUP":
            out.startup = f[1]
        elif tag == "Q":
            q.setdefault(f[1], {})[int(f[2])] = [decode(w, real) for w in f[3:]]
        elif tag == "TV":
            out.target_valid[int(f[1])] = int(f[2])
        elif tag == "IK":
            out.ik[int(f[1])] = (int(f[2]), np.array([decode(w, real) for w in f[3:]]))
        elif tag == "IKC":
            out.ikc[int(f[1]), int(f[2])] = (int(f[3]),
                                             np.array([decode(w, real) for w in f[4:]]))
        elif tag == "IKN":
            vals = [decode(w, real) for w in f[3:]]
            out.ikn[int(f[1])] = (int(f[2]), np.array(vals[:-1]), vals[-1])
        elif tag == "STACK":
            out.stack[f[1]] = int(f[2])
        elif tag == "END":
            out.complete = True
    out.q = {k: np.array([v[i] for i in sorted(v)]) for k, v in q.items()}
    return out


# --- code size and stack use ----------------------------------------------------------

def function_sizes(b: Build) -> dict[str, int]:
    """Code bytes of each function of the generated object (`nm --size-sort -S`)."""
    nm = run_checked(["arm-none-eabi-nm", "--size-sort", "-S", str(b.obj)], b.workdir).stdout
    sizes = {}
    for line in nm.splitlines():
        f = line.split()
        if len(f) == 4 and f[2] in "Tt":
            sizes[f[3]] = int(f[1], 16)
    return sizes


def stack_usage(b: Build) -> dict[str, tuple[int, str]]:
    """Own frame of each function (bytes, static/dynamic/bounded) from the .su file."""
    su = {}
    for line in b.su.read_text().splitlines():
        loc, size, kind = line.rsplit("\t", 2)
        su[loc.rsplit(":", 1)[-1]] = (int(size), kind)
    return su


def stack_worst(b: Build) -> dict[str, int]:
    """Deepest stack of each function including the generated functions it calls (from
    -fcallgraph-info=su); calls into libm/libgcc are not counted."""
    text = b.ci.read_text()
    own = {t: int(s) for t, s in re.findall(
        r'node: \{ title: "(\w+)" label: "[^"]*?\\n(\d+) bytes', text)}
    edges: dict[str, list[str]] = {}
    for src, dst in re.findall(r'edge: \{ sourcename: "(\w+)" targetname: "(\w+)"', text):
        edges.setdefault(src, []).append(dst)

    def depth(f: str, seen: frozenset) -> int:
        callees = [depth(c, seen | {f}) for c in edges.get(f, ()) if c in own and c not in seen]
        return own.get(f, 0) + max(callees, default=0)

    return {f: depth(f, frozenset()) for f in own}


def image_size(b: Build) -> dict[str, int]:
    """text/data/bss of the whole linked image (harness, startup, newlib libm included)."""
    out = run_checked(["arm-none-eabi-size", "-A", "-d", str(b.elf)], b.workdir).stdout
    total = {"text": 0, "data": 0, "bss": 0}
    for line in out.splitlines():
        f = line.split()
        if len(f) == 3 and f[0].startswith("."):
            sec, size = f[0], int(f[1])
            if sec in (".text", ".ARM.exidx", ".ARM.extab"):
                total["text"] += size
            elif sec == ".data":
                total["data"] += size
            elif sec == ".bss":
                total["bss"] += size
    return total


def object_size(b: Build) -> dict[str, int]:
    """text/data/bss of the generated object alone (`arm-none-eabi-size`)."""
    out = run_checked(["arm-none-eabi-size", str(b.obj)], b.workdir).stdout.splitlines()
    text, data, bss = (int(x) for x in out[1].split()[:3])
    return {"text": text, "data": data, "bss": bss}
