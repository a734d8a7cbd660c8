"""The progress bar of one :func:`armkit.simulate` call (tqdm on a terminal's stderr, made by
the batch driver's ``_batch.progress_bar``), shown only for a run expected to take more
than ``PROGRESS_AFTER`` seconds, judged from its pace after its first report (the first may
include compiling the kernels)."""

from __future__ import annotations

import threading
import time
from typing import Any

from .._batch import progress_bar

PROGRESS_AFTER = 2.0  # seconds of expected run time before a progress bar shows


class Progress:
    """``update(fraction)`` as a run goes; ``close()`` at its end (a context manager)."""

    def __init__(self, enabled: bool, what: str) -> None:
        self.enabled, self.what = enabled, what
        self.first: tuple[float, float] | None = None
        self.bar: Any = None
        self.lock = threading.Lock()

    def update(self, fraction: float) -> None:
        if not self.enabled:
            return
        with self.lock:
            now = time.perf_counter()
            if self.first is None:
                self.first = (now, fraction)
                return
            if self.bar is None:
                t1, f1 = self.first
                if now - t1 < 0.2 or fraction <= f1:
                    return
                if (now - t1) / (fraction - f1) * (1 - fraction) < PROGRESS_AFTER:
                    return
                form = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}"
                self.bar = progress_bar(self.what, 100, bar_format=form)
                if self.bar is None:  # not a terminal
                    self.enabled = False
                    return
            self.bar.n = min(100.0, round(100 * fraction, 1))
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
