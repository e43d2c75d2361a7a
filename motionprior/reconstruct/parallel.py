"""Independent windows solved on several threads at once.

The per-window solves are batched torch ops that release the GIL; on a small CPU, two threads
of them keep both cores busier than one thread with torch's intra-op parallelism alone.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, TypeVar

import torch

T = TypeVar("T")

#: Fewest windows per thread (smaller parts lose more to per-call costs than a thread gives).
MIN_WINDOWS_PER_WORKER = 8


def window_parts(n: int, workers: int, device: torch.device | str = "cpu") -> list[slice]:
    """Contiguous, near-equal parts of ``n`` windows, one per thread.

    ``workers`` 0 means ``torch.get_num_threads()`` on the CPU and 1 elsewhere (a GPU runs one
    stream of kernels); no part has fewer than :data:`MIN_WINDOWS_PER_WORKER` windows.

    Example:
        >>> window_parts(59, 2)
        [slice(0, 30, None), slice(30, 59, None)]
        >>> window_parts(10, 2)
        [slice(0, 10, None)]
    """
    if workers == 0:
        workers = torch.get_num_threads() if torch.device(device).type == "cpu" else 1
    k = max(1, min(int(workers), n // MIN_WINDOWS_PER_WORKER))
    cuts = [round(i * n / k) for i in range(k + 1)]
    return [slice(a, b) for a, b in zip(cuts[:-1], cuts[1:])]


def map_parts(fn: Callable[[slice], T], parts: list[slice]) -> list[T]:
    """``[fn(p) for p in parts]``, on one thread per part when there are several.

    The workers run under the caller's grad mode (a thread-local setting); an exception in one
    is raised here.

    Example:
        >>> map_parts(lambda p: p.stop - p.start, window_parts(40, 2))
        [20, 20]
    """
    if len(parts) == 1:
        return [fn(parts[0])]
    grad = torch.is_grad_enabled()

    def run(p: slice) -> T:
        with torch.set_grad_enabled(grad):
            return fn(p)

    with ThreadPoolExecutor(len(parts)) as pool:
        return list(pool.map(run, parts))
