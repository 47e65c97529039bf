"""Lane (SIMD) copies of the generated step functions: several steps of a path in one call.

A Newton iteration evaluates the step term ``phi(q_k, q_{k+1})`` (and its derivatives) at every
step of a path, the same straight-line code on different numbers. CasADi generates it for one
step in scalar ``casadi_real`` variables; :func:`lane_source` rewrites that code for GCC's vector
extension (``msv_v``: MSV_LANES doubles in one register, :func:`lane_flags`), so one call
evaluates that many steps at once (``newton_driver.c`` gathers the steps into lanes and scatters
the results back). Lane by lane the arithmetic is the scalar code's, bit for bit, except sin and
cos: libm's scalar calls were 17 % of a batched rod solve, so the lanes compute them themselves
(fdlibm's kernels, within 2 ulp of libm; ~9x faster per sin-cos pair). Measured in a C harness:
step Hessian, 4 lanes with AVX2, rod 2.0x, triple pendulum 2.6x, rod3d 3.4x faster per step
(docs/measurements.md).

The rewrite is textual and knows the few constructs CasADi emits for these functions: inputs
``arg[i]? arg[i][j] : 0``, constants, the arithmetic operators, comparisons and ``!`` (0/1
values), ``c ? x : y`` selections, and calls of ``sqrt``, ``sin``, ``cos``, ``fabs``, ``fmax``,
``fmin``, ``atan2`` and ``casadi_sq`` (sin, cos, sqrt and fabs as vector code, the others lane
by lane). Code with anything else (work arrays,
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
typedef unsigned long long msv_u __attribute__((vector_size(8 * MSV_LANES)));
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
/* sqrt and fabs in vector instructions (the -O1 compile of large solvers does not vectorise the
 * lane loops); sqrt is correctly rounded either way, so the values are libm's */
#if defined(__AVX__) && MSV_LANES == 4
#include <immintrin.h>
static inline msv_v msv_vsqrt(msv_v x) { return (msv_v)_mm256_sqrt_pd((__m256d)x); }
#elif defined(__SSE2__) && MSV_LANES == 2
#include <emmintrin.h>
static inline msv_v msv_vsqrt(msv_v x) { return (msv_v)_mm_sqrt_pd((__m128d)x); }
#else
MSV_LANEWISE1(msv_vsqrt, sqrt)
#endif
static inline msv_v msv_vfabs(msv_v x) { return (msv_v)((msv_m)x & ~(msv_m)MSV_C(-0.0)); }
/* sin and cos in the lanes (libm's scalar calls were 17 % of a batched rod solve): the quadrant
 * n = rint(x 2 / pi) by the 1.5 2^52 shift (its low mantissa bits are n mod 4), r = x - n pi / 2
 * in three 33-bit parts of pi / 2 and a tail (exact products for |n| < 2^20), then fdlibm's kernels on
 * [-pi/4, pi/4] (k_sin.c, k_cos.c; under 1 ulp). Lanes with |x| beyond MSV_TRIG_LIMIT, inf or NaN
 * take libm's value. Both kernels run in every lane (the quadrants differ between lanes). */
#define MSV_TRIG_LIMIT 8.0e5
static inline __attribute__((always_inline)) void msv_vsincos(msv_v x, msv_v* s, msv_v* c) {
  const msv_v shift = MSV_C(6755399441055744.0); /* 1.5 2^52 */
  msv_v t = x * MSV_C(6.36619772367581382433e-01) + shift;
  msv_v n = t - shift;
  msv_m q = (msv_m)t;
  msv_v r = x - n * MSV_C(1.57079632673412561417e+00);
  r = r - n * MSV_C(6.07710050630396597660e-11);
  r = r - n * MSV_C(2.02226624871116645580e-21);
  r = r - n * MSV_C(8.47842766036889956997e-32);
  msv_v z = r * r, v = z * r;
  msv_v ps = MSV_C(8.33333333332248946124e-03) +
             z * (MSV_C(-1.98412698298579493134e-04) +
                  z * (MSV_C(2.75573137070700676789e-06) +
                       z * (MSV_C(-2.50507602534068634195e-08) +
                            z * MSV_C(1.58969099521155010221e-10))));
  msv_v sr = r + v * (MSV_C(-1.66666666666666324348e-01) + z * ps);
  msv_v pc = z * (MSV_C(4.16666666666666019037e-02) +
                  z * (MSV_C(-1.38888888888741095749e-03) +
                       z * (MSV_C(2.48015872894767294178e-05) +
                            z * (MSV_C(-2.75573143513906633035e-07) +
                                 z * (MSV_C(2.08757232129817482790e-09) +
                                      z * MSV_C(-1.13596475577881948265e-11))))));
  msv_v hz = MSV_C(0.5) * z, w = MSV_C(1.0) - hz;
  msv_v cr = w + (((MSV_C(1.0) - w) - hz) + z * pc);
  msv_m odd = -(q & 1), sign = (msv_m)MSV_C(-0.0);
  msv_m sv = (odd & (msv_m)cr) | (~odd & (msv_m)sr), cv = (odd & (msv_m)sr) | (~odd & (msv_m)cr);
  *s = (msv_v)(sv ^ ((msv_m)((msv_u)q << 62) & sign));
  *c = (msv_v)(cv ^ ((msv_m)((msv_u)(q + 1) << 62) & sign));
  {
    msv_m wild = ~(((msv_m)x & ~sign) <= (msv_m)MSV_C(MSV_TRIG_LIMIT)); /* |x| > limit, inf, NaN */
    int l;
    for (l = 0; l < MSV_LANES; ++l)
      if (wild[l]) {
        (*s)[l] = sin(x[l]);
        (*c)[l] = cos(x[l]);
      }
  }
}
static inline __attribute__((always_inline)) msv_v msv_vsin(msv_v x) {
  msv_v s, c;
  msv_vsincos(x, &s, &c);
  return s;
}
static inline __attribute__((always_inline)) msv_v msv_vcos(msv_v x) {
  msv_v s, c;
  msv_vsincos(x, &s, &c);
  return c;
}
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
