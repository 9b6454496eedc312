"""Build of the optional compiled path; everything else is in pyproject.toml.

The extension ``ppsfda_fast.engine._fastmodes`` is the CPython binding of the C99
solver library ``src/libppsfda`` (which includes the generated headers,
``generated/*.h``), with a variant of the solver per instruction set, chosen at run
time (``src/libppsfda/dispatch.c``).  It is optional: without a C compiler the package installs and
uses NumPy only.
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "ppsfda_fast.engine._fastmodes",
            # the solver ppsfda.c is not a source: each isa_*.c includes it, compiled for one
            # instruction set, and dispatch.c chooses between them at every call
            sources=[
                "src/fastmodes/fastmodes.c",
                "src/libppsfda/dispatch.c",
                "src/libppsfda/isa_baseline.c",
                "src/libppsfda/isa_avx2.c",
                "src/libppsfda/isa_avx512.c",
            ],
            # included, not compiled alone: the solver and the headers (rebuilt when they change)
            depends=["src/libppsfda/ppsfda.c", "src/libppsfda/ppsfda.h", "src/libppsfda/portable.h"],
            include_dirs=["generated", "src/libppsfda"],
            # complex products and quotients without the overflow guards of Annex G:
            # the moduli here are far from the limits of double; no floating-point trap is
            # relied on, so the selects of the lane loops (ppsfda.c) may compute both sides
            # and vectorize (-ffp-contract stays off under -std=c99: no fused products)
            extra_compile_args=[
                "-O3",
                "-std=c99",
                "-fcx-limited-range",
                "-fno-math-errno",
                "-fno-trapping-math",
                "-pthread",
            ],
            extra_link_args=["-pthread"],
            optional=True,
        )
    ]
)
