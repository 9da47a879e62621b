"""What this process may use: memory it can still allocate, and cores for the solver.

A leaf module (standard library only), read by the memory estimate
(:mod:`hcvis._engine.memory`), the 3D solver (:mod:`hcvis._engine.solvers3d`) and the field files
(:mod:`hcvis._files.field_file`), so none of them imports another for it.

:func:`available_bytes` is the least of what the machine has free (``MemAvailable``), what
the process's cgroup still allows (``memory.max - memory.current`` at every level of
``/sys/fs/cgroup``, cgroup v2) and what its address-space limit (``RLIMIT_AS``, e.g.
``prlimit --as``) leaves above its current size (``VmSize``).
"""

from __future__ import annotations

import os
import resource

__all__ = ["available_bytes", "solver_threads", "USABLE_FRACTION"]

#: Files read for the limits (tests point them at a fake tree).
MEMINFO = "/proc/meminfo"
SELF_STATUS = "/proc/self/status"
SELF_CGROUP = "/proc/self/cgroup"
CGROUP_ROOT = "/sys/fs/cgroup"

#: Part of the available memory a computation may plan to use.
USABLE_FRACTION = 0.9


def _meminfo_available() -> int | None:
    try:
        with open(MEMINFO, encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _read_int(path: str) -> int | None:
    """An integer file (``max`` and unreadable files are None)."""
    try:
        with open(path, encoding="ascii") as fh:
            text = fh.read().strip()
    except OSError:
        return None
    if not text or text == "max":
        return None
    try:
        return int(text)
    except ValueError:
        return None


def _cgroup_headroom() -> int | None:
    """Least ``memory.max - memory.current`` from the process's cgroup up to the root."""
    try:
        with open(SELF_CGROUP, encoding="ascii") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    rel = None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) == 3 and parts[0] == "0":  # cgroup v2 unified hierarchy
            rel = parts[2]
    if rel is None:
        return None
    best = None
    path = os.path.normpath(os.path.join(CGROUP_ROOT, rel.lstrip("/")))
    root = os.path.normpath(CGROUP_ROOT)
    while True:
        limit = _read_int(os.path.join(path, "memory.max"))
        if limit is not None:
            used = _read_int(os.path.join(path, "memory.current")) or 0
            room = max(0, limit - used)
            best = room if best is None else min(best, room)
        if path == root or not path.startswith(root):
            break
        path = os.path.dirname(path)
    return best


def _address_space_headroom() -> int | None:
    """``RLIMIT_AS`` (soft) minus the current ``VmSize``; None when unlimited."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    size = 0
    try:
        with open(SELF_STATUS, encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    size = int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return max(0, soft - size)


def available_bytes() -> int | None:
    """Bytes this process can still allocate (see the module docstring); None if unknown."""
    known = [v for v in (_meminfo_available(), _cgroup_headroom(), _address_space_headroom())
             if v is not None]
    return min(known) if known else None


def solver_threads() -> int:
    """Threads for the block solves: the cores this process may use (at most 4)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))
