"""Build of the compiled engine; everything else is in pyproject.toml.

The extension ``ppsfda_fast.engine._fastmodes`` is the CPython binding of the C99
solver library ``src/libppsfda`` (which includes the generated headers,
``generated/*.h``), with a variant of the solver per instruction set, chosen at run
time (``src/libppsfda/dispatch.c``).

It is optional in one sense only: when no C compiler is found (the configured
compiler's program is not on the PATH, or MSVC is not installed), the package installs
without it and uses NumPy; the runtime says so (``ppsfda --version``, a warning at
import).  When a compiler is found, a failed build fails the install, with the
compiler's message: never a quiet fallback.

GCC and clang build it with the flags of the extension below; MSVC with
:data:`MSVC_FLAGS` (its complex numbers are the struct layer of ``src/libppsfda/cplx.h``,
the same bits; its build has the baseline variant only, ``src/libppsfda/portable.h``).
No MSVC build is tested here (the project's machines run Linux): the Windows wheels of
cibuildwheel are the first.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.errors import PlatformError

#: GCC's: complex products without the NaN recovery of Annex G (the quotients are spelled
#: out in src/libppsfda/cplx.h); dropped where the compiler has no such flag (clang before
#: 18, whose products then call __muldc3 only where both parts of the naive product are
#: NaN: the same bits elsewhere, tests/c/test_portable_builds.py)
LIMITED_RANGE = "-fcx-limited-range"

#: MSVC's flags in place of the extension's (GCC's spelling): optimized, no value-changing
#: floating-point transformations (cplx.h also turns contraction off), C11 (inline, _Pragma)
MSVC_FLAGS = ["/O2", "/fp:precise", "/std:c11"]


def compiler_missing(compiler: object) -> str | None:
    """Why ``compiler`` (a setuptools compiler, customized) cannot build the C99 engine,
    or None when it can try: its program is not on the PATH, or MSVC is not installed."""
    if getattr(compiler, "compiler_type", "") == "msvc":
        try:
            if not getattr(compiler, "initialized", True):
                compiler.initialize()  # type: ignore[attr-defined]
        except PlatformError as missing:  # setuptools found no Visual C++ build tools
            return f"no C compiler found ({missing})"
        return None
    program = (getattr(compiler, "compiler_so", None) or [""])[0]
    if not shutil.which(program):
        return f"no C compiler found (CC={program or '(none)'} is not on the PATH)"
    return None


def accepts(compiler: object, flag: str) -> bool:
    """Whether ``compiler`` compiles an empty C file with ``flag``."""
    with tempfile.TemporaryDirectory() as folder:
        source = Path(folder, "flag.c")
        source.write_text("int ppsfda_flag;\n")
        try:
            compiler.compile([str(source)], output_dir=folder, extra_postargs=[flag])  # type: ignore[attr-defined]
        except Exception:
            return False
    return True


class BuildEngine(build_ext):
    """``build_ext`` that skips the engine only when no compiler is found (the reason is
    printed), and otherwise builds it with the extension's flags (:data:`LIMITED_RANGE`
    only where the compiler accepts it; :data:`MSVC_FLAGS` for MSVC); a build error
    propagates (the extension is not ``optional``)."""

    def build_extensions(self) -> None:
        reason = compiler_missing(self.compiler)
        if reason is not None:
            print(
                f"ppsfda: {reason}: the compiled engine is not built; the NumPy engine serves (over 10x slower on batches)"
            )
            self.extensions = []
            return
        if self.compiler.compiler_type == "msvc":
            for extension in self.extensions:
                extension.extra_compile_args, extension.extra_link_args = list(MSVC_FLAGS), []
        elif not accepts(self.compiler, LIMITED_RANGE):
            for extension in self.extensions:
                extension.extra_compile_args = [f for f in extension.extra_compile_args if f != LIMITED_RANGE]
        super().build_extensions()


setup(
    cmdclass={"build_ext": BuildEngine},
    ext_modules=[
        Extension(
            "ppsfda_fast.engine._fastmodes",
            # the solver ppsfda.c is not a source: each isa_*.c includes it, compiled for one
            # instruction set, and dispatch.c chooses between them at every call
            sources=[
                "src/fastmodes/fastmodes.c",
                "src/fastmodes/float_repr.c",
                "src/libppsfda/dispatch.c",
                "src/libppsfda/isa_baseline.c",
                "src/libppsfda/isa_avx2.c",
                "src/libppsfda/isa_avx512.c",
                "src/libppsfda/track.c",
            ],
            # included, not compiled alone: the solver and the headers (rebuilt when they change)
            depends=[
                "src/libppsfda/ppsfda.c",
                "src/libppsfda/ppsfda.h",
                "src/libppsfda/portable.h",
                "src/libppsfda/cplx.h",
                "src/libppsfda/axes.h",
                "src/fastmodes/float_repr.h",
            ],
            include_dirs=["generated", "src/libppsfda"],
            # complex products without the guards of Annex G (the quotients are cplx.h's):
            # the moduli here are far from the limits of double; no floating-point trap is
            # relied on, so the selects of the lane loops (ppsfda.c) may compute both sides
            # and vectorize (-ffp-contract stays off under -std=c99: no fused products)
            extra_compile_args=[
                "-O3",
                "-std=c99",
                "-fcx-limited-range",  # LIMITED_RANGE, spelled out: tests/helpers/c_harness.py reads this list
                "-fno-math-errno",
                "-fno-trapping-math",
                "-pthread",
            ],
            extra_link_args=["-pthread"],
        )
    ],
)
