"""The machine a benchmark ran on, recorded beside its ratios (shared by every benchmark)."""

from __future__ import annotations

import importlib
import os
import platform
from pathlib import Path


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe(*packages: str) -> dict:
    """CPU, core count, load, Python and the versions of ``packages`` (e.g. ``"numpy"``)."""
    info = {
        "cpu": _cpu(),
        "nproc": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()} {platform.machine()}",
        "python": platform.python_version(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    for name in packages:
        info[name] = importlib.import_module(name).__version__
    return info


def summary(info: dict) -> str:
    """One line for the benchmark's printout."""
    versions = ", ".join(f"{k} {v}" for k, v in info.items()
                         if k not in ("cpu", "nproc", "system", "python", "load_average"))
    return (f"{info['cpu']}, {info['nproc']} cores, {info['system']}, Python {info['python']}, "
            f"{versions}; load average {info['load_average']}")
