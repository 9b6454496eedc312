"""The machine a measurement ran on, for the benchmark and reproduction reports."""

from __future__ import annotations

import os
import platform
from importlib import metadata

from ppsfda_fast.engine import compiled

#: the distributions whose versions decide the speed
PACKAGES = ("numpy", "scipy", "sympy", "python-flint")


def _cpu() -> str:
    cpu = platform.processor() or platform.machine() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            cpu = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), cpu)
    except OSError:
        pass
    return cpu


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine() -> dict[str, str]:
    """CPU model, cores, load, OS, Python and library versions, whether the extension is built."""
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "unknown"
    return {
        "CPU": _cpu(),
        "logical cores": str(os.cpu_count()),
        "load average (1, 5, 15 min) at the end": load,
        "OS": platform.platform(),
        "Python": f"{platform.python_implementation()} {platform.python_version()}",
        **{package: _version(package) for package in PACKAGES},
        "compiled extension": "built" if compiled.AVAILABLE else "not built",
    }


def one_line() -> str:
    """:func:`machine` in one sentence (load left out)."""
    m = machine()
    versions = ", ".join(f"{package} {m[package]}" for package in PACKAGES)
    return (
        f"{m['CPU']} ({m['logical cores']} logical CPUs), {m['OS']}, {m['Python']}, {versions}, "
        f"compiled extension {m['compiled extension']}"
    )
