"""Lane (SIMD) copies of the generated step functions: several steps of a path in one call.

A Newton iteration evaluates the step term ``phi(q_k, q_{k+1})`` (and its derivatives) at every
step of a path, the same straight-line code on different numbers. CasADi generates it for one
step in scalar ``casadi_real`` variables; :func:`lane_source` rewrites that code for GCC's vector
extension (``msv_v``: :data:`LANES` doubles in one register), so one call evaluates that many steps
at once, lane by lane bit for bit the same arithmetic (``newton_driver.c`` gathers the steps into
lanes and scatters the results back). Measured in a C harness (no floating-point freedoms, so the
results are bitwise equal to the scalar code's): step Hessian, 4 lanes with AVX2, rod 2.0x,
triple pendulum 2.6x, rod3d 3.4x faster per step (docs/measurements.md).

The rewrite is textual and knows the few constructs CasADi emits for these functions: inputs
``arg[i]? arg[i][j] : 0``, constants, the arithmetic operators, comparisons and ``!`` (0/1
values), ``c ? x : y`` selections, and calls of ``sqrt``, ``sin``, ``cos``, ``fabs``, ``fmax``,
``fmin``, ``atan2`` and ``casadi_sq`` (lane by lane). Code with anything else (work arrays,
loops, other helpers) is refused with ValueError, and the driver then keeps its scalar path.
"""

from __future__ import annotations

import platform
import re
from functools import lru_cache
from pathlib import Path

# The lane helpers. A selection blends bit patterns, so the lane not taken may hold inf or NaN
# (se2_log's theta / sin(theta) at theta = 0) without touching the result.
_HEADER = r"""
typedef double msv_v __attribute__((vector_size(8 * MSV_LANES)));
typedef long long msv_m __attribute__((vector_size(8 * MSV_LANES)));
#if MSV_LANES == 4
#define MSV_C(c) ((msv_v){(c), (c), (c), (c)})
#elif MSV_LANES == 2
#define MSV_C(c) ((msv_v){(c), (c)})
#else
#error "MSV_LANES must be 2 or 4"
#endif
#define MSV_B(m) ((msv_v)((m) & (msv_m)MSV_C(1.0)))
#define MSV_LT(x, y) MSV_B((x) < (y))
#define MSV_LE(x, y) MSV_B((x) <= (y))
#define MSV_GT(x, y) MSV_B((x) > (y))
#define MSV_GE(x, y) MSV_B((x) >= (y))
#define MSV_EQ(x, y) MSV_B((x) == (y))
#define MSV_NE(x, y) MSV_B((x) != (y))
#define MSV_NOT(x) MSV_B((x) == 0)
#define MSV_SEL(c, x, y) \
  ((msv_v)((((c) != 0) & (msv_m)((x) - MSV_C(0.0))) | (((c) == 0) & (msv_m)((y) - MSV_C(0.0)))))
#define MSV_LANEWISE1(name, f)                                \
  static inline msv_v name(msv_v x) {                         \
    msv_v r;                                                  \
    int l;                                                    \
    for (l = 0; l < MSV_LANES; ++l) r[l] = f(x[l]);           \
    return r;                                                 \
  }
#define MSV_LANEWISE2(name, f)                                \
  static inline msv_v name(msv_v x, msv_v y) {                \
    msv_v r;                                                  \
    int l;                                                    \
    for (l = 0; l < MSV_LANES; ++l) r[l] = f(x[l], y[l]);     \
    return r;                                                 \
  }
MSV_LANEWISE1(msv_vsqrt, sqrt)
MSV_LANEWISE1(msv_vsin, sin)
MSV_LANEWISE1(msv_vcos, cos)
MSV_LANEWISE1(msv_vfabs, fabs)
MSV_LANEWISE2(msv_vfmax, fmax)
MSV_LANEWISE2(msv_vfmin, fmin)
MSV_LANEWISE2(msv_vatan2, atan2)
static inline msv_v msv_vsq(msv_v x) { return x * x; }
"""

_CALLS = {
    "sqrt": "msv_vsqrt",
    "sin": "msv_vsin",
    "cos": "msv_vcos",
    "fabs": "msv_vfabs",
    "casadi_fabs": "msv_vfabs",
    "fmax": "msv_vfmax",
    "fmin": "msv_vfmin",
    "atan2": "msv_vatan2",
    "casadi_sq": "msv_vsq",
}
_COMPARISONS = {"<": "LT", "<=": "LE", ">": "GT", ">=": "GE", "==": "EQ", "!=": "NE"}
_NAME = r"[a-z]\w*"
_NUMBER = r"[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?"
_VALUE = rf"(?:{_NAME}|{_NUMBER})"
_WRAPPER = re.compile(
    r"CASADI_SYMBOL_EXPORT int (\w+)\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\)\{\n\s*return casadi_f(\d+)\("
)


def lane_source(source: str, names: tuple[str, ...]) -> str:
    """The lane helpers and a lane copy ``v<name>(const msv_v** arg, msv_v** res)`` of each
    generated function ``names`` in CasADi's ``source``; ValueError if one cannot be rewritten."""
    indices = dict(_WRAPPER.findall(source))
    parts = [_HEADER]
    for name in names:
        if name not in indices:
            raise ValueError(f"no generated function {name!r}")
        parts.append(_lane_function(source, int(indices[name]), f"v{name}"))
    return "\n".join(parts)


_INPUT = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_CONSTANT = re.compile(rf"^(\s*{_NAME})=({_NUMBER});$")
_COMPARISON = re.compile(rf"\(({_NAME})(<=|>=|==|!=|<|>)({_NAME})\)")
_SELECTION = re.compile(rf"\(({_NAME})\?({_VALUE}):({_VALUE})\)")
_NEGATION = re.compile(rf"\(!({_NAME})\)")
_CALL = re.compile(r"\b(" + "|".join(_CALLS) + r")\(")


def _lane_function(source: str, index: int, name: str) -> str:
    """The lane copy ``name`` of the generated ``casadi_f<index>``."""
    head = (
        f"static int casadi_f{index}(const casadi_real** arg, casadi_real** res, "
        "casadi_int* iw, casadi_real* w, int mem) {\n"
    )
    start = source.find(head)
    if start < 0:
        raise ValueError(f"no body of casadi_f{index}")
    body = source[start + len(head) : source.index("\n}\n", start)]
    lines = []
    for line in body.split("\n"):
        line = _INPUT.sub(r"arg[\1][\2]", line.replace("casadi_real", "msv_v"))
        line = _CONSTANT.sub(r"\1=MSV_C(\2);", line)
        line = _COMPARISON.sub(
            lambda m: f"MSV_{_COMPARISONS[m.group(2)]}({m.group(1)},{m.group(3)})", line
        )
        line = _SELECTION.sub(r"MSV_SEL(\1,\2,\3)", line)
        line = _NEGATION.sub(r"MSV_NOT(\1)", line)
        line = _CALL.sub(lambda m: _CALLS[m.group(1)] + "(", line)
        _check(line)
        lines.append(line)
    return f"static int {name}(const msv_v** arg, msv_v** res) {{\n" + "\n".join(lines) + "\n}\n"


def _check(line: str) -> None:
    """Refuse a rewritten line with a construct the lanes do not support."""
    if re.search(r"\bw\[|\biw\[|\bfor\b|\bwhile\b|\?|casadi_\w+\(", line):
        raise ValueError(f"cannot rewrite for lanes: {line.strip()}")
    for call in re.findall(r"\b([a-z_]\w*)\(", line):
        if call not in _CALLS.values() and not call.startswith("MSV_") and call != "if":
            raise ValueError(f"cannot rewrite the call {call}() for lanes")


@lru_cache(maxsize=1)
def lane_flags() -> tuple[int, tuple[str, ...]]:
    """``(lanes, compiler flags)`` for this machine: 4 lanes with ``-mavx2`` where the CPU has
    AVX2 (x86-64 Linux, read from /proc/cpuinfo), else 2 lanes (SSE2 or NEON registers, no flag).
    ``-mavx2`` does not enable FMA contraction, so round-off stays that of the scalar code."""
    machine = platform.machine().lower()
    if machine in ("x86_64", "amd64"):
        try:
            flags = Path("/proc/cpuinfo").read_text()
        except OSError:
            flags = ""
        if re.search(r"^flags\s*:.*\bavx2\b", flags, re.M):
            return 4, ("-mavx2", "-Wno-psabi")
    return 2, ("-Wno-psabi",)
