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

    polars_allocator()
    set_option = mallopt()
    if set_option is None:
        return
    set_option(M_MMAP_THRESHOLD, 32 << 20)  # glibc's largest
    set_option(M_TRIM_THRESHOLD, 256 << 20)
    # One arena for every thread. The writer's formatting threads would otherwise each get an arena
    # of their own, and each would keep up to the trim threshold of freed chunks (+120 MB at 1e5).
    set_option(M_ARENA_MAX, 1)


def polars_allocator() -> None:
    """Settings of polars' own allocator (jemalloc), read when polars loads; left alone when polars is
    already loaded or the user set them.

    - ``_RJEM_MALLOC_CONF`` = :data:`POLARS_MALLOC_CONF`: freed pages go back at once. Each chunk's
      frame and CSV text are freed on polars' threads; left muzzy, they made a 1e6-sample run's peak
      memory vary by 250 MB from run to run (0.98-1.23 GB; 0.98-1.05 with it).
    - ``POLARS_THP=1`` (polars' own switch): transparent huge pages for polars' arrays and CSV text,
      so a 2 MB page is faulted in where 512 were: 370 000-430 000 page faults at 1e6 samples became
      140 000 (about 1 s less CPU time in three paired runs, +20 MB peak memory).
    """
    if "polars" in sys.modules:
        return
    os.environ.setdefault("_RJEM_MALLOC_CONF", POLARS_MALLOC_CONF)
    os.environ.setdefault("POLARS_THP", "1")
