"""Progress of a long campaign: a tqdm bar with rate and ETA on a terminal, else one line per
finished run (logs, CI), else nothing."""

from __future__ import annotations

import sys


def progress_bar(total: int, enabled: bool, desc: str, unit: str, log_lines: bool = False):
    """A tqdm bar of ``total`` ``unit``s (ETA from the smoothed rate), or a :class:`NoBar`
    whose ``lines`` tells the caller to print one line per finished run instead."""
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is a dependency, but a missing bar must not stop a benchmark
        enabled = False
    if not enabled:
        bar = NoBar()
        bar.lines = log_lines
        return bar
    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, mininterval=0.5, smoothing=0.1)


class NoBar:
    """No bar (not a terminal, or disabled)."""

    lines = True

    def update(self, n=1):
        pass

    def set_postfix_str(self, *args, **kwargs):
        pass

    def close(self):
        pass
