"""The allocators of a long ``lepes id`` run's process, glibc's and polars' (docs/perf.md)."""

from __future__ import annotations

import os
import sys

POLARS_MALLOC_CONF = "muzzy_decay_ms:0"
"""jemalloc setting of polars' allocator in a long run (polars adds it after its own
``dirty_decay_ms:500,muzzy_decay_ms:1000``): unused pages are returned at once (MADV_DONTNEED) instead
of first lazily (MADV_FREE, "muzzy"), which Linux takes back only under memory pressure, so they
still counted in the process's resident memory for a second."""


def keep_freed_memory() -> None:
    """Let glibc reuse freed arrays instead of returning them to the system at each free: a long run
    frees and allocates chunk-sized arrays thousands of times, and every return is paid again in page
    faults (~0.5 s of system time at 1e6 samples). This command's process only; not glibc: no effect."""
    from lepes_dyn.glibc_malloc import M_ARENA_MAX, M_MMAP_THRESHOLD, M_TRIM_THRESHOLD, mallopt

    set_option = mallopt()
    if set_option is None:
        return
    set_option(M_MMAP_THRESHOLD, 32 << 20)  # glibc's largest
    set_option(M_TRIM_THRESHOLD, 256 << 20)
    # One arena for every thread. The writer's formatting threads would otherwise each get an arena
    # of their own, and each would keep up to the trim threshold of freed chunks (+120 MB at 1e5).
    set_option(M_ARENA_MAX, 1)


def polars_returns_memory() -> None:
    """Have polars' own allocator (jemalloc, read from ``_RJEM_MALLOC_CONF`` when polars loads) return
    freed pages at once (:data:`POLARS_MALLOC_CONF`). Each chunk's frame and CSV text are freed on
    polars' threads; left muzzy, they made a 1e6-sample run's peak memory vary by 250 MB from run to
    run (0.98-1.23 GB; 0.98-1.05 with it). Left alone when polars is already loaded or the variable is set."""
    if "polars" not in sys.modules:
        os.environ.setdefault("_RJEM_MALLOC_CONF", POLARS_MALLOC_CONF)
