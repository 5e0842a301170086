"""What machine and software a benchmark ran on (for the JSON and the README)."""
from __future__ import annotations

import datetime as _dt
import os
import platform
import resource
import sys


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def peak_rss_bytes() -> int:
    """Peak resident set size of this process so far: VmHWM from /proc/self/status where there is one
    (ru_maxrss on Linux survives fork + exec, so a child started by a big parent would report the
    parent's peak), else ru_maxrss (KiB on Linux, bytes on macOS)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(r if sys.platform == "darwin" else r * 1024)


def threading_layer() -> str:
    """How frames use threads: the band loop on shadelab's own thread pool (`backends.software.schedule`),
    and numba's threading layer for the parallel setup of large meshes, once one has run."""
    import numba

    try:
        return f"shadelab thread pool; numba {numba.threading_layer()} for large meshes' setup"
    except ValueError:
        return "shadelab thread pool"


def machine_info() -> dict:
    import numba
    import numpy

    try:
        import llvmlite.binding as ll
        host = ll.get_host_cpu_name()
    except Exception:  # pragma: no cover
        host = None
    return {
        "cpu_model": cpu_model(),
        "llvm_cpu": host,
        "cores": os.cpu_count(),
        "affinity_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "numba_version": numba.__version__,
        "numpy_version": numpy.__version__,
        "python_version": platform.python_version(),
        "platform": platform.platform(),
        "threading_layer": threading_layer(),
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }
