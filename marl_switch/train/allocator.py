"""Keep freed memory in the process, so an update does not page-fault its tensors in every time.

Every update allocates and frees the same tens of MB (a minibatch's activations, the
gradients, the first head layer's 6.7 MB of them). glibc serves an allocation above its
mmap threshold with fresh pages, which the kernel zero-fills on first touch, and gives the
top of the heap back to the kernel beyond its trim threshold, so the same pages are faulted
in again at the next update. Raising both thresholds once keeps those pages in the process:
9-19 % less update time on the reference machine (docs/speed.md), the same results bit for
bit (where memory comes from changes no arithmetic). The cost is that a process keeps its
peak heap until it exits; a training process runs at its peak throughout anyway.

Only processes marl-switch owns call this (the CLI, ``compare``'s workers): a library
function should not change the allocator of a user's process.
"""

from __future__ import annotations

import ctypes
import sys

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
"""glibc's ``mallopt`` parameter numbers (malloc.h)."""

MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
"""Allocations below this come from the heap: glibc's largest allowed value on 64-bit Linux."""
TRIM_THRESHOLD_BYTES = 512 * 1024 * 1024
"""Free memory kept at the top of the heap before any is given back to the kernel."""


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds for this process; False where there is no glibc."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):  # musl and other C libraries: nothing to tune
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    )
