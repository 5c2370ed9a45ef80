"""Random hierarchies of every class the cascade must solve exactly (issue #8, item 3).

A case is a list of levels; a level is a list of task specs ``("eq", J, b)`` or
``("in", J, lower, upper)``. :func:`to_hqp` turns specs into hqp tasks, :func:`to_bounds` into
the reference form ``(A, lower, upper)``. Every generator takes a ``numpy`` Generator, so a
seed fixes a case. No import of hqp except in :func:`to_hqp`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

INF = np.inf
FREE = 1e12  # the "no bound" of LexLS-style files


def _rows(rng, m, n):
    return rng.standard_normal((m, n))


def _ineq_bounds(rng, m, width=(0.0, 1.5), center=2.0):
    c = rng.uniform(-center, center, m)
    w = rng.uniform(*width, m)
    kind = rng.integers(0, 3, m)  # 0 two-sided, 1 upper only, 2 lower only
    lo = np.where(kind == 1, -INF, c - w)
    hi = np.where(kind == 2, INF, c + w)
    return lo, hi


def _sizes(rng, n_range, p_range):
    return int(rng.integers(*n_range)), int(rng.integers(*p_range))


def equality_generic(rng):
    n, p = _sizes(rng, (2, 51), (1, 31))
    return [[("eq", _rows(rng, m, n), rng.uniform(-1, 1, m))] for m in rng.integers(1, 4, p)]


def equality_rank_deficient(rng):
    """Duplicated rows, combinations of higher rows, conflicting targets."""
    n, p = _sizes(rng, (2, 31), (2, 16))
    seen: list[np.ndarray] = []
    levels = []
    for _ in range(p):
        m = int(rng.integers(1, 4))
        J = _rows(rng, m, n)
        if seen and rng.random() < 0.7:
            old = np.vstack(seen)
            k = int(rng.integers(1, min(3, old.shape[0]) + 1))
            J[0] = rng.standard_normal(k) @ old[rng.choice(old.shape[0], k, replace=False)]
        if m >= 2 and rng.random() < 0.4:
            J[1] = J[0] * rng.choice([-2.0, 1.0, 3.0])  # duplicated (scaled) row
        seen.append(J)
        levels.append([("eq", J, rng.uniform(-1, 1, m))])
    return levels


def mixed(rng, n_range=(2, 21), p_range=(1, 16)):
    n, p = _sizes(rng, n_range, p_range)
    levels = []
    for _ in range(p):
        tasks = []
        if rng.random() < 0.6:
            m = int(rng.integers(1, 4))
            tasks.append(("in", _rows(rng, m, n), *_ineq_bounds(rng, m)))
        if rng.random() < 0.6 or not tasks:
            m = int(rng.integers(1, 3))
            tasks.append(("eq", _rows(rng, m, n), rng.uniform(-1, 1, m)))
        levels.append(tasks)
    return levels


def uvms_like(rng):
    """13 variables, 9–20 levels, as the UVMS stacks: limits first, then tasks."""
    return mixed(rng, (13, 14), (9, 21))


def infeasible_inequality(rng):
    """Inequality levels that cannot be met: contradictory pairs, against higher levels too."""
    n, p = _sizes(rng, (2, 16), (2, 10))
    levels, prev = [], None
    for _ in range(p):
        a = _rows(rng, 1, n)
        c = rng.uniform(-1, 1)
        gap = rng.uniform(0.1, 2.0)
        J = np.vstack([a, a * rng.uniform(0.5, 2.0), _rows(rng, 1, n)])
        lo = np.array([-INF, (c + gap) * (J[1] @ a[0]) / (a[0] @ a[0]), -0.5])
        hi = np.array([c, INF, 0.5])
        if prev is not None and rng.random() < 0.5:
            J[2] = prev[0]
            lo[2], hi[2] = rng.uniform(3, 5), INF  # far from what the higher level allowed
        levels.append([("in", J, lo, hi)])
        prev = J
        if rng.random() < 0.5:
            levels.append([("eq", _rows(rng, 2, n), rng.uniform(-1, 1, 2))])
    return levels


def lower_equals_upper(rng):
    """``lower == upper`` rows inside an Inequality (the plain LexLS encoding)."""
    n, p = _sizes(rng, (2, 21), (1, 12))
    levels = []
    for _ in range(p):
        m = int(rng.integers(1, 5))
        J = _rows(rng, m, n)
        lo, hi = _ineq_bounds(rng, m)
        eq = rng.random(m) < 0.5
        b = rng.uniform(-1, 1, m)
        lo, hi = np.where(eq, b, lo), np.where(eq, b, hi)
        levels.append([("in", J, lo, hi)])
    return levels


def large_bounds(rng):
    """One-sided rows, ±1e12 "free" sides, very large finite bounds."""
    levels = mixed(rng, (2, 21), (1, 12))
    for tasks in levels:
        for i, t in enumerate(tasks):
            if t[0] == "in":
                lo, hi = t[2].copy(), t[3].copy()
                lo[~np.isfinite(lo)] = -FREE
                hi[~np.isfinite(hi)] = FREE
                big = rng.random(lo.size) < 0.3
                lo = np.where(big, -(10 ** rng.uniform(6, 9, lo.size)), lo)
                tasks[i] = ("in", t[1], lo, hi)
    return levels


def scaled_rows(rng):
    """Rows scaled by 10^U(−6, 6) within and across levels (targets scaled alike or not)."""
    levels = mixed(rng, (2, 21), (1, 12))
    alike = rng.random() < 0.5
    for tasks in levels:
        for i, t in enumerate(tasks):
            s = 10 ** rng.uniform(-6, 6, t[1].shape[0])
            k = s if alike else np.ones_like(s)
            J = t[1] * s[:, None]
            tasks[i] = ("eq", J, t[2] * k) if t[0] == "eq" else ("in", J, t[2] * k, t[3] * k)
    return levels


def near_singular(rng):
    """Jacobians with a singular value 1e-6..1e-3 of the largest (well above the rank tolerance).

    Below ~1e-6 the level optima of these stacks are fixed by double precision only to about
    cond·eps·‖ẏ‖ ≈ 1e-8 relative: the reference and hqp, both KKT-certified, then differ by
    more than the 1e-8 criterion measures (docs/numerics.md).
    """
    levels = mixed(rng, (3, 21), (1, 10))
    for tasks in levels:
        for i, t in enumerate(tasks):
            J = t[1]
            U, s, Vt = np.linalg.svd(J, full_matrices=False)
            s[-1] = s[0] * 10 ** rng.uniform(-6, -3)
            tasks[i] = (t[0], (U * s) @ Vt, *t[2:])
    return levels


def tiny(rng):
    """1–3 variables: zero rows, duplicates, parallel rows, more rows than variables."""
    n, p = _sizes(rng, (1, 4), (1, 7))
    levels = []
    for _ in range(p):
        tasks = []
        m = int(rng.integers(1, 4))
        J = rng.integers(-2, 3, (m, n)).astype(float)
        kind = "in" if rng.random() < 0.5 else "eq"
        if kind == "in":
            tasks.append(("in", J, *_ineq_bounds(rng, m, center=1.0)))
        else:
            tasks.append(("eq", J, rng.integers(-2, 3, m).astype(float)))
        levels.append(tasks)
    return levels


def empty_and_zero(rng):
    """Empty levels, zero rows, rows with two infinite bounds."""
    levels = mixed(rng, (2, 16), (1, 10))
    out = []
    for tasks in levels:
        if rng.random() < 0.3:
            out.append([])
        for i, t in enumerate(tasks):
            J = t[1].copy()
            J[rng.random(J.shape[0]) < 0.3] = 0.0
            if t[0] == "in":
                lo, hi = t[2].copy(), t[3].copy()
                free = rng.random(lo.size) < 0.2
                lo[free], hi[free] = -INF, INF
                tasks[i] = ("in", J, lo, hi)
            else:
                tasks[i] = ("eq", J, t[2])
        out.append(tasks)
    if all(not level for level in out):
        out.append([("eq", np.ones((1, levels[0][0][1].shape[1])), np.ones(1))])
    return out


CLASSES: dict[str, Callable] = {
    "equality": equality_generic,
    "rank-deficient": equality_rank_deficient,
    "mixed": mixed,
    "uvms-like": uvms_like,
    "infeasible": infeasible_inequality,
    "lower==upper": lower_equals_upper,
    "large-bounds": large_bounds,
    "scaled": scaled_rows,
    "near-singular": near_singular,
    "tiny": tiny,
    "empty-zero": empty_and_zero,
}


def case(name: str, seed: int):
    return CLASSES[name](np.random.default_rng([seed, list(CLASSES).index(name)]))


def to_bounds(levels, n: int):
    out = []
    for tasks in levels:
        if not tasks:
            out.append((np.zeros((0, n)), np.zeros(0), np.zeros(0)))
            continue
        A = np.vstack([t[1] for t in tasks])
        lo = np.concatenate([t[2] if t[0] == "eq" else t[2] for t in tasks])
        hi = np.concatenate([t[2] if t[0] == "eq" else t[3] for t in tasks])
        out.append((A, lo.astype(float), hi.astype(float)))
    return out


def n_vars(levels) -> int:
    return next(t[1].shape[1] for tasks in levels for t in tasks)


def to_hqp(levels):
    import hqp

    out = []
    for k, tasks in enumerate(levels):
        level = []
        for i, t in enumerate(tasks):
            name = f"L{k}t{i}"
            if t[0] == "eq":
                level.append(hqp.Equality(t[1], t[2], name=name))
            else:
                level.append(hqp.Inequality(t[1], t[2], t[3], name=name))
        out.append(level)
    return out


def exact(got: float, want: float) -> bool:
    """The issue's criterion: ‖w_k‖² within 1e-8 relative or 1e-10 absolute."""
    return abs(got - want) <= 1e-8 * abs(want) + 1e-10


def first_wrong_level(got, want) -> int | None:
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        if not exact(g, w):
            return k
    return None
