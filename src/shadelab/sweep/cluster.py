"""Where a sweep's tasks run: a `LocalCluster` of worker processes (one numba thread each), or an
existing Dask cluster reached at a scheduler address.

Local workers get `NUMBA_NUM_THREADS=1` and the parent's kernel cache folder (and mesh folder), so they
load the kernels the parent's cache holds instead of each compiling them. Remote workers are started by
whoever runs the cluster (`dask worker ... --nthreads 1`, see docs/reference.md); each is offered the
client's cache folder before it imports the kernels (`adopt_cache`: used where it sees that folder, a shared
file system). Before the first task, `Cluster.warm` compiles what the workers still lack, one method once per
shared folder, saying "workers compiling kernels (n of m)" as it goes.
"""
from __future__ import annotations

import contextlib
import logging
import os
from dataclasses import dataclass

from ..errors import ShadelabError

#: Variables local workers inherit from the parent when it has them set.
PASSED_ENV = ("SHADELAB_CACHE_DIR", "SHADELAB_MESHES", "NUMBA_CACHE_DIR", "XDG_CACHE_HOME")

#: How long to wait for a scheduler to answer and for its first worker to join.
CONNECT_SECONDS = 10


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def worker_env() -> dict[str, str]:
    env = {k: os.environ[k] for k in PASSED_ENV if os.environ.get(k)}
    env["SHADELAB_CACHE_DIR"] = client_cache_root()  # the folder this process uses, whatever chose it
    env["NUMBA_NUM_THREADS"] = "1"
    return env


def _kernel_cache():
    """`shadelab._jit.CACHE`, by importlib (a module whose text imports the kernels' module is hashed into
    their cache key, and a sweep module must not be: test_sweep.py)."""
    import importlib

    return importlib.import_module("shadelab._jit").CACHE


def client_cache_root() -> str:
    """This process's kernel cache folder (`SHADELAB_CACHE_DIR`, else numba's or the XDG default), absolute:
    what the workers are offered, so that a cache warmed here (`shadelab compile`) serves them too."""
    return os.path.abspath(_kernel_cache().root)


def adopt_cache(root: str) -> str:
    """On a worker, before it imports the kernels: use the client's cache folder `root` when this worker
    sees it (a shared file system, or the same machine), so it loads the kernels compiled there instead of
    compiling its own. A worker that has imported them already keeps its folder (numba's cache is fixed at
    import). Returns the folder this worker's kernels will use."""
    import sys

    jit = sys.modules.get("shadelab._jit")
    if jit is not None:
        return jit.CACHE.root
    if os.path.isdir(root) and os.access(root, os.R_OK | os.X_OK):
        os.environ["SHADELAB_CACHE_DIR"] = root
    return _kernel_cache().root


def cold_methods(names: list[str]) -> dict:
    """On a worker: its host, its kernel cache folder and which of `names` it has not compiled yet."""
    import socket

    from ..compiling import compiled

    CACHE = _kernel_cache()
    return {"host": socket.gethostname(), "folder": CACHE.folder if CACHE.mode == "write" else None,
            "cold": [n for n in names if not compiled(n)]}


def compile_on_worker(name: str) -> float:
    """On a worker: compile (or load) method `name`'s kernels; seconds."""
    from ..compiling import compile_method

    return compile_method(name)


def plan_compiles(cold: dict[str, dict]) -> list[tuple[str, str]]:
    """(worker address, method) compiles for `cold` (address -> `cold_methods`' answer): each method once
    per cache folder that workers share (same host, same writable folder: one compiles, the others load),
    spread over those workers in turn; once per worker where its folder is its own."""
    groups: dict = {}
    for addr in sorted(cold):
        c = cold[addr]
        key = (c["host"], c["folder"]) if c["folder"] else (addr,)
        groups.setdefault(key, []).append(addr)
    out = []
    for addrs in groups.values():
        todo = list(dict.fromkeys(n for a in addrs for n in cold[a]["cold"]))
        for i, name in enumerate(todo):
            have = [a for a in addrs if name in cold[a]["cold"]]
            out.append((have[i % len(have)], name))
    return out


def worker_info() -> dict:
    """What a worker runs with (called on every worker before a sweep)."""
    import importlib

    from .. import __version__
    from ..backends import backend_class

    backend_class("software")  # imports the kernels' module, which sets numba's cache folder
    # by importlib: a module whose text imports numba is hashed into the kernels' cache key (_jit)
    numba = importlib.import_module("numba")

    return {"version": __version__, "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "cache_dir": numba.config.CACHE_DIR, "pid": os.getpid(),
            "malloc_trim_threshold": os.environ.get("MALLOC_TRIM_THRESHOLD_")}


@dataclass
class Cluster:
    """A Dask client and, when the sweep started one, its LocalCluster (closed with `close`)."""

    client: object
    local: object = None
    address: str = ""

    @property
    def workers(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1)["workers"])

    @property
    def threads(self) -> int:
        return sum(self.client.nthreads().values())

    def info(self) -> dict:
        """worker address -> worker_info(); ShadelabError when the workers cannot run shadelab. First each
        worker is offered this process's kernel cache folder (`adopt_cache`)."""
        try:
            self.client.run(adopt_cache, client_cache_root())
            return self.client.run(worker_info)
        except Exception as e:  # noqa: BLE001  (an import error on a worker comes back as itself)
            raise ShadelabError(f"the workers at {self.address} cannot run shadelab "
                                f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from None

    def warm(self, names: list[str], note=None) -> int:
        """Compile the kernels of `names` on the workers that lack them, before any task, saying so:
        "workers compiling kernels (n of m)" as each finishes (each method once per shared cache folder).
        Returns m (0: every worker had them)."""
        from distributed import as_completed

        names = list(dict.fromkeys(names))
        todo = plan_compiles(self.client.run(cold_methods, names))
        if not todo:
            return 0
        say = note or (lambda line: None)
        say(f"workers compiling kernels (0 of {len(todo)}: {', '.join(dict.fromkeys(n for _, n in todo))})")
        futs = [self.client.submit(compile_on_worker, name, workers=[addr], allow_other_workers=False,
                                   pure=False) for addr, name in todo]
        for i, fut in enumerate(as_completed(futs), 1):
            fut.result()  # a compile that fails is the sweep's error, as a task's would be
            say(f"workers compiling kernels ({i} of {len(todo)})")
        return len(todo)

    def close(self, quiet: bool = False) -> None:
        """Close the client (and the LocalCluster); `quiet`: without Dask's warnings about the tasks
        that closing cancels (after Ctrl-C)."""
        with quiet_dask() if quiet else contextlib.nullcontext():
            self.client.close()
            if self.local is not None:
                self.local.close()

    def __enter__(self) -> Cluster:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@contextlib.contextmanager
def quiet_dask():
    """This process's `distributed` loggers at CRITICAL for the block (levels restored after it)."""
    names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while the block starts worker processes, which inherit that (Python and asyncio
    leave an ignored SIGINT alone): Ctrl-C in a terminal signals the whole process group, and the sweep,
    not each worker with a KeyboardInterrupt traceback, is what stops. Only from the main thread."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def local_cluster(workers: int | None = None) -> Cluster:
    """A LocalCluster of `workers` processes (default: one per core), one thread each."""
    from distributed import Client, LocalCluster

    import dask

    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ShadelabError(f"--workers: must be at least 1, got {n}")
    # Dask starts workers with MALLOC_TRIM_THRESHOLD_=65536, which turns off glibc's adaptive mmap
    # threshold: every frame's and mesh's large arrays would then be fresh pages (sys time doubled here).
    # silence_logs: the workers' stderr is the sweep's; their warnings (a cancelled task when Ctrl-C stops
    # the sweep, an event loop held by a compile) are Dask's bookkeeping, not the user's: errors only
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}), \
            _sigint_ignored():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               env=worker_env(), silence_logs=logging.ERROR)
    return Cluster(Client(cluster), cluster, cluster.scheduler_address)


def connect(address: str) -> Cluster:
    """A client of the scheduler at `address` (tcp://host:8786), once it has at least one worker."""
    from distributed import Client

    try:
        client = Client(address, timeout=f"{CONNECT_SECONDS}s")
    except (OSError, TimeoutError, ValueError) as e:
        raise ShadelabError(f"--scheduler {address}: cannot connect "
                            f"({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    try:
        client.wait_for_workers(1, timeout=CONNECT_SECONDS)
    except TimeoutError:
        client.close()
        raise ShadelabError(f"--scheduler {address}: no worker joined within {CONNECT_SECONDS} s "
                            "(start one with `dask worker ADDRESS --nthreads 1`)") from None
    return Cluster(client, None, address)
