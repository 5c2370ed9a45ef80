"""``report.md``: what each solver reports per level besides times (docs/benchmark.md).

The compiled cascade kernel solves every level in one compiled call and times no level
(:mod:`benchmarks.timing`); per level it reports which way the level was answered
(``Solution.status``: ``closed-form``, ``active-set`` — a certified working set, no backend QP
— or ``locked``) and per solve which path answered (``numba`` or the reference ``fallback``,
warm-started or not). This table shows those shares on the breakdown's sampled stacks.
"""

from __future__ import annotations

from .format import table


def _cell(shares: dict[str, float]) -> str:
    if not shares:
        return "–"
    return " / ".join(f"{name} {100 * share:.0f} %" for name, share in shares.items())


def _path_cell(paths: dict[str, int]) -> str:
    solves = paths.get("solves", 0)
    if not solves:
        return "–"
    named = [(k, v) for k, v in paths.items() if k not in ("solves", "warm")]
    if not named:
        return "not reported"
    text = ", ".join(f"{k} {100 * v / solves:.0f} %" for k, v in named)
    return text + f" (warm {100 * paths.get('warm', 0) / solves:.0f} %)"


def status_table(breakdown: dict) -> str:
    """Per method, the share of each ``Solution.status`` per level and the answering path;
    empty when the stored breakdown predates these fields."""
    methods = breakdown.get("methods", {})
    if not any("status" in m for m in methods.values()):
        return ""
    keys = breakdown["levels"]
    rows = [
        [f"`{name}`"]
        + [_cell(m.get("status", {}).get(k, {})) for k in keys]
        + [_path_cell(m.get("paths", {}))]
        for name, m in methods.items()
    ]
    header = ["method"] + [f"L{k}" for k in keys] + ["path (solves)"]
    note = (
        "Per level, how it was answered (`Solution.status`, share of the sampled stacks), and "
        "which path answered the solve (`Solution.extras['kernel']`). The compiled cascade "
        "kernel (`cascade:*`, one compiled call for all levels) reports these instead of "
        "per-level times, so its *Lk*, *min-norm* and *other* cells above are empty and "
        "*solve()* is its whole call."
    )
    return table(header, rows, "l" + "l" * (len(keys) + 1)) + "\n\n" + note
