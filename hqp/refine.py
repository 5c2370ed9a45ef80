"""Lexicographic iterative refinement of the cascade's answer (docs/numerics.md, §2 step 10).

A near-singular stack fixes ``ẏ`` along a direction its rows barely see (``σ`` = 1e-6) only
through those rows' residuals; computed in double precision at ``‖ẏ‖`` = 1e6 they carry
round-off ``eps · ‖ẏ‖ ≈ 1e-9``, which leaves ``ẏ`` free by ``1e-9 / σ`` = 1e-3 along that
direction, and a lower level that sees it strongly is then off by 1e-7 relative (fuzz class
``near-singular``; a 50-digit solve of the same stack puts both hqp and the independent
reference outside 1e-8 there). The *representation* of ``ẏ`` in double is not the limit —
rounding the exact optimum changes every residual by round-off only — the *computed residuals*
are.

So once the cascade has found its answer, its structure is read off: every inequality row held
at a bound (within round-off), and per level the least-squares rows (equality rows and rows
left with a slack, at their target). Their residuals are computed **exactly rounded**
(error-free products by Dekker's splitting, summed by :func:`math.fsum`), and the same
lexicographic equality problem is solved once more for the correction, in double precision —
classical mixed-precision iterative refinement: the correction is small, so its own round-off
is small, and the accuracy is that of the residuals. The refined point is kept only if no
inequality row it does not hold becomes violated.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .answer_structure import AnswerStructure
from .exact import (
    exact_interval_residuals,
    exact_residuals,
    level_value_difference,
    outside_beyond_rounding,
)
from .free_gradient import polish
from .hierarchy import StackedLevel
from .level_order import (
    at_its_rounding,
    level_value,
    level_values,
    lex_order,
    reading_order,
    rounding_band,
    tie,
)
from .lsi import graded_lstsq, row_norms
from .numerics import (
    INWARD_ROUNDINGS,
    MAX_ADDED_HOLDS,
    CascadeNumerics,
    numerical_rank,
)
from .tasks import interval_residual

#: Refinement steps: the first brings the residuals to the accuracy of their exact
#: evaluation, a second catches what the first step's own rounding left (it moved ẏ by 1e-7
#: where the first moved it by 5 on fuzz case ``near-singular`` 77000309); none is needed after.
REFINEMENT_STEPS = 2


def refine(
    levels: list[StackedLevel],
    x: np.ndarray,
    num: CascadeNumerics,
    finish: Callable[[list[StackedLevel], np.ndarray], np.ndarray] = lambda levels, x: x,
) -> np.ndarray:
    """``x`` after :data:`REFINEMENT_STEPS` steps of lexicographic iterative refinement, the
    polish (:func:`_polished`) and ``finish`` (the cascade's: the search of the last places,
    :mod:`hqp.last_place`).

    Held rows left outside beyond their own rounding are read as slack rows too, and the
    lexicographically better result kept (docs/numerics.md §2 step 10; ``scaled`` 1224003697:
    a row the optimum leaves 0.116 outside, held, made every correction 1.1e6 long). The two
    readings are compared once each is finished (:func:`_reading_compare`): a level off by
    the rounding of ``ẏ`` is what the finish corrects, and must not decide before it.
    Compared refined only, the second reading (the rounded optimum to the median component)
    lost on level 0 at 1.7e-10, which its last places then meet, and the first, kept, stayed
    wrong at level 9 (1.9e-7 for an optimum of 0; fuzz ``scaled`` 1233004573 on every
    backend)."""
    if not levels or x.size == 0 or not np.all(np.isfinite(x)):
        return finish(levels, x)

    def finished(outside_as_slack: bool) -> np.ndarray:
        refined = _refine_with(levels, x, num, outside_as_slack=outside_as_slack)
        return finish(levels, _polished(levels, refined, num))

    best = finished(False)
    if _reads_differently(levels, x, num):
        other = finished(True)
        apart = AnswerStructure(levels, x, num, outside_as_slack=True).slack_only_here(
            AnswerStructure(levels, x, num)
        )
        best = other if _reading_compare(levels, other, best, apart) < 0 else best
    return best


def _reading_compare(
    levels: list[StackedLevel], a: np.ndarray, b: np.ndarray, apart: np.ndarray
) -> int:
    """Which of the second reading's answer ``a`` and the first's ``b`` is better: ``a`` if
    :func:`_second_reading_stands`, else :func:`_lex_compare` with ties only within the
    rounding band. Two structures are two answers, and a lower level's gain bought by a
    higher level's difference beyond the rounding of ``ẏ`` — however far below the criterion —
    is a wrong structure's. Level 1 at 6.9e-21 against 9.6e-22 (optimum 0; band 1e-23) bought
    level 3 a value 3.4e-8 relative *below* its optimum, and with the criterion's ties that
    reading was kept (fuzz ``near-singular`` 1235004322 on every solver; the other is the
    rounded optimum). ``apart``: the rows the second reading alone takes as slack rows."""
    order = reading_order(levels, a, b, float(np.linalg.norm(b)))
    if order > 0 and _second_reading_stands(levels, a, b, apart):
        return -1
    return order


def _second_reading_stands(
    levels: list[StackedLevel], a: np.ndarray, b: np.ndarray, apart: np.ndarray
) -> bool:
    """Is the second reading's answer ``a`` consistent where the readings differ, and no
    worse than ``b`` above that beyond the rounding of ``ẏ``?

    The readings take the same rows the same way above the first level ``k`` with a row in
    ``apart``; there ``a`` read them as slack rows, and if ``a`` leaves every one outside
    beyond its own rounding, ``a`` is a stationary point of level ``k``'s own objective and
    ``b``, which meets them, is not. So ``a`` stands unless ``b`` is better above ``k`` on a
    level where ``a`` is not at its rounding (:func:`at_its_rounding`), or better at ``k``
    beyond a tie. Levels 0–4 of ``scaled`` 1245004274, both readings at their rounding (level
    0 differs by 0.0075 of one squared unit of it), decided for ``b``, which meets a row of
    level 5 that the optimum leaves 5.7e5 units outside: level 5 6e-11 and level 8 2.1e-8
    relative above their optima on every solver. On ``near-singular`` 1235004322, ``b``,
    better at the level of the rows apart (2.9e-11) and *below* the optimum at the next
    (3.4e-8) after its level 1 at the rounding, is kept out by the same rule: it is the
    second reading that leaves its rows apart outside."""
    cuts = np.cumsum([level.J.shape[0] for level in levels])[:-1]
    per_level = np.split(apart, cuts)
    with_rows = [k for k, rows in enumerate(per_level) if rows.any()]
    if not with_rows:
        return False
    for k in with_rows:
        J, lo, up = levels[k].J[per_level[k]], levels[k].lower, levels[k].upper
        w = exact_interval_residuals(J, a, lo[per_level[k]], up[per_level[k]])
        if not outside_beyond_rounding(J, a, w).all():
            return False
    k, scale = with_rows[0], float(np.linalg.norm(b))
    for level in levels[:k]:
        d = level_value_difference(level.J, a, b, level.lower, level.upper)
        if d > rounding_band(level, scale) and not at_its_rounding(level, a):
            return False
    fa, fb = level_value(levels[k], a), level_value(levels[k], b)
    return fa - fb <= tie(rounding_band(levels[k], scale), fa, fb)


def _polished(levels: list[StackedLevel], x: np.ndarray, num: CascadeNumerics) -> np.ndarray:
    """``x`` after the polish of large residuals (:mod:`hqp.free_gradient`), kept if it is
    lexicographically better (exact residuals, the ties of :func:`_lex_compare`): it corrects
    ``ẏ`` along directions the double correction could not place, level by level, each level
    below a polished one corrected again in what is left free. Judged so, it places
    ``near-singular`` 1235003981's level 4 (‖w‖² = 9, σ_min 3.5e-6): the refined point's
    level 5 was 8.2e-9 relative above its optimum and levels 6–8 up to 1.5e-8 below theirs,
    which a rule that no level get worse refused to give back. Before the levels below were
    corrected again, lexicographic judgement kept a polish that took ``scaled`` 1226004268's
    level 1 from 5e-11 to 8e-14 (both 0 to the criterion) with level 3 at 3.7e3."""
    candidate = polish(levels, x, num, AnswerStructure(levels, x, num))
    if candidate is x or not np.all(np.isfinite(candidate)):
        return x
    return candidate if _lex_compare(levels, candidate, x) < 0 else x


def _refine_with(levels, x: np.ndarray, num: CascadeNumerics, outside_as_slack: bool):
    for step in range(REFINEMENT_STEPS):
        refined = _refine_once(levels, x, num, first=step == 0, outside_as_slack=outside_as_slack)
        if refined is x:
            break
        x = refined
    return _onto_met_rows(levels, x, num, outside_as_slack)


def _reads_differently(levels: list[StackedLevel], x: np.ndarray, num: CascadeNumerics) -> bool:
    """Does reading rows outside beyond their rounding as slack rows change the structure?

    Held rows that become slack rows, and met rows left free by the tolerance (``active_tol ·
    ‖ẏ‖``) that become slack rows too: a level-8 row of norm 1.4e3 left 3e-7 outside at
    ‖ẏ‖ = 2.2e5 was read as met, the correction of its level then moved ẏ by 5.2e5 and was
    refused, and level 0 stayed 470× above its optimum (fuzz ``scaled`` 1226003904)."""
    return not AnswerStructure(levels, x, num).same_reading(
        AnswerStructure(levels, x, num, outside_as_slack=True)
    )


def _onto_met_rows(
    levels: list[StackedLevel], x: np.ndarray, num: CascadeNumerics, outside_as_slack: bool = False
) -> np.ndarray:
    """``x`` moved by a few units in its last places so that every met row it leaves by
    round-off (exact residuals) is met exactly, or ``x`` if that does not succeed.

    A row of norm 2.6e6 at ‖ẏ‖ = 2.3e4 moves by 6e-6 per unit in the last place of ``ẏ``;
    left outside its bound by two of them, its level reads ‖w‖² = 5e-10 where the optimum is
    0 (fuzz ``scaled`` 2026006824, 4242012739) — a correction below the resolution of ``ẏ``,
    which the refinement does not apply. Here the rows held are aimed ``INWARD_ROUNDINGS``
    roundings inside their bound, and so is every met row the step then pushes out (at most
    ``MAX_ADDED_HOLDS`` more, one round each); the result is kept only if no met row is
    farther out than before, one is nearer, and no level is worse (exact residuals, each
    level on its own: :func:`_no_level_worse_anywhere`)."""
    if not levels or x.size == 0 or not np.all(np.isfinite(x)):
        return x
    s = AnswerStructure(levels, x, num, outside_as_slack)
    J, lo, up = s.met
    if J.shape[0] == 0:
        return x
    out = exact_interval_residuals(J, x, lo, up)
    if not np.any(out != 0):
        return x
    margin = INWARD_ROUNDINGS * np.finfo(float).eps * (np.abs(J) @ np.abs(x))
    aimed = out != 0
    for k in np.flatnonzero(aimed):
        s.hold(int(k), bool(out[k] > 0), float(margin[k]))
    for _ in range(MAX_ADDED_HOLDS + 1):
        candidate = x + _correction(s, x, num)
        after = exact_interval_residuals(J, candidate, lo, up)
        pushed = np.abs(after) > np.abs(out)
        if not pushed.any():
            break
        # A met row the step pushes out (by round-off: 4e-14 while it brought a row of norm
        # 3.2e6 in from 1.5e-5, fuzz ``scaled`` 2213006725) is aimed inside too, and the step
        # computed again, as the rows a refinement step crosses (_refine_once).
        if (pushed & aimed).any():
            return x
        for k in np.flatnonzero(pushed):
            s.hold(int(k), bool(after[k] > 0), float(margin[k]))
        aimed |= pushed
    else:
        return x
    if not np.abs(after).sum() < np.abs(out).sum():
        return x
    return candidate if _no_level_worse_anywhere(levels, x, candidate) else x


def _no_level_worse_anywhere(levels: list[StackedLevel], x, candidate) -> bool:
    """Is no level of ``candidate`` worse than at ``x`` by more than the band of
    :func:`_lex_compare` (``(LAST_PLACE_FRACTION · eps · ‖J_k‖ · ‖ẏ‖)²``; exact residuals)?

    The last, inward step only moves ``ẏ`` in its last places to put met rows inside: it
    must not trade one level for another there. Judged lexicographically at the rounding of
    each level (:func:`_no_level_worse`), it took level 2 from 2e-11 to 5.3e-10 for a level
    3 row (fuzz ``scaled`` 2213006724), and from 1.7e-9 to 2.8e-9 (2213006791), both levels
    within ``(n · eps · ‖J_k‖ · ‖ẏ‖)²`` of their rows' rounding."""
    scale = float(np.linalg.norm(x))
    for level in levels:
        if level_value(level, candidate) > level_value(level, x) + rounding_band(level, scale):
            return False
    return True


def _refine_once(
    levels: list[StackedLevel], x, num: CascadeNumerics, first=True, outside_as_slack=False
) -> np.ndarray:
    """One step of lexicographic iterative refinement (module docstring); ``x`` if refused.

    ``first``: the first step, whose correction is within the last places of ẏ only if no
    component moves by more than one unit in its own last place (:func:`_below_resolution`).
    The next step corrects what that step's own rounding left, below ``n · eps · ‖ẏ‖`` by
    construction, and is judged as such a correction (kept only where it makes a level better
    before any is worse): applied unchecked because it moved a component 16 units, it took a
    level from 3.9e-11 to 1.1e-10, for an optimum of 0 (fuzz ``scaled`` 2712008258 on osqp).

    A correction that leaves a met row holds that row at the bound it crossed and is computed
    again (an active-set step on the structure); a candidate reached that way is kept only if
    no level is worse than at ``x`` (exact residuals, lexicographically)."""
    s = AnswerStructure(levels, x, num, outside_as_slack)
    for added in range(MAX_ADDED_HOLDS + 1):
        delta = _correction(s, x, num)
        candidate = x + delta
        if _below_resolution(delta, x) if first else _below_normwise_resolution(delta, x):
            # A correction within the last places of ẏ only rounds it again: a row of norm 1e6
            # at ‖ẏ‖ = 4e5 moves by 1e-4 per unit of the last place, and such a correction
            # put a met row on the wrong side of its bound (``scaled`` 77000466). It is kept
            # only where it makes a level better (exact residuals) before any is worse: rows
            # of norm 1.9e6 at ‖ẏ‖ = 1.6e5 left 5 units off read ‖w‖² = 1.2e-9 for an optimum
            # of 0 (``scaled`` 2026006082).
            return candidate if _lex_compare(levels, candidate, x) < 0 else x
        crossed = _most_violated(s, x, candidate, num)
        if crossed is None:
            if not np.linalg.norm(delta) <= np.linalg.norm(x):
                # A correction larger than the answer is not a refinement: the structure read
                # off is not the answer's (a level's rows nearly inside the held rows' span, σ
                # just above rank_tol, turned a residual of 1e-16 into a step of 6e4;
                # near-singular 77000666).
                return x
            if added and not _no_level_worse(levels, x, candidate, num):
                return x
            return candidate
        if s.is_held(crossed[0]):
            return x  # a held row the correction does not meet: the structure is not the answer's
        s.hold(*crossed)
    return x


def _below_resolution(delta: np.ndarray, x: np.ndarray) -> bool:
    """Does the correction move no component of ``ẏ`` by more than one unit in its last place
    (``np.spacing``)? Such a correction only rounds ``ẏ`` again.

    Componentwise, not normwise: ``n · eps · ‖ẏ‖`` took a correction that moved a component 39
    units in its last place (one 1e3 times smaller than ‖ẏ‖) for rounding, and the correction
    was judged by the guard of sub-resolution ones, which a level at 2e-23 → 4e-23 (half a unit
    of its rows' last place either way) refused: level 2 stayed at 2.5e-10 where the correction,
    the 50-digit optimum rounded to double, reads 5e-12 (fuzz ``scaled`` 2213006768 on osqp;
    2213006881 on osqp and daqp, 2412007270 on osqp alike)."""
    return bool(np.all(np.abs(delta) <= np.spacing(np.abs(x))))


def _below_normwise_resolution(delta: np.ndarray, x: np.ndarray) -> bool:
    """Is the correction below ``n · eps · ‖ẏ‖`` (what rounding ``ẏ`` can move, normwise)?"""
    return not np.linalg.norm(delta) > x.size * np.finfo(float).eps * np.linalg.norm(x)


def _correction(s: AnswerStructure, x: np.ndarray, num: CascadeNumerics) -> np.ndarray:
    """The step that solves the structure's lexicographic equality problem with exact
    residuals (held rows, then each level's least-squares rows, then minimum norm)."""
    n = x.size
    H = s.H / s.h_norm[:, None]
    r_h = -exact_residuals(s.H, x, s.h) / s.h_norm if H.shape[0] else np.zeros(0)
    delta, Z = _held_step(H, r_h, n, num)
    for J, target, norms in s.ls:
        if J.shape[0] == 0 or Z.shape[1] == 0:
            continue
        A = J / norms[:, None]
        r = -exact_residuals(J, x, target) / norms - A @ delta
        U, sv, Vt = np.linalg.svd(A @ Z, full_matrices=True)
        rank = numerical_rank(sv, num.rank_tol)
        if rank == 0:
            continue
        if rank == A.shape[0]:
            t = U[:, :rank].T @ r
        else:
            t = graded_lstsq(norms[:, None] * U[:, :rank], norms * r, num.lstsq_rcond)
        delta = delta + Z @ (Vt[:rank].T @ (t / sv[:rank]))
        Z = Z @ Vt[rank:].T
    if Z.shape[1]:  # the final stage: minimum norm along what no level fixes
        delta = delta - Z @ (Z.T @ (x + delta))
    return delta


def _most_violated(s: AnswerStructure, x, candidate, num: CascadeNumerics):
    """The met row (held or free) that the segment from ``x`` to the candidate leaves first,
    beyond what ``x`` did and beyond ``feasibility_tol · ‖ẏ‖`` (unit rows, exact residuals),
    as in an active set's ratio test: ``(index, at_upper)``, or None."""
    tol = num.feasibility_tol * float(np.linalg.norm(candidate))
    J, lo, up = s.met
    if J.shape[0] == 0:
        return None
    zero = np.zeros(J.shape[0])
    norms = row_norms(J)
    y0 = exact_residuals(J, x, zero) / norms
    y1 = exact_residuals(J, candidate, zero) / norms
    before = np.abs(interval_residual(y0, lo / norms, up / norms))
    after = interval_residual(y1, lo / norms, up / norms)
    out = np.flatnonzero(np.abs(after) > np.maximum(before, tol))
    if out.size == 0:
        return None
    above = after[out] > 0
    bound = np.where(above, up[out] / norms[out], lo[out] / norms[out])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (bound - y0[out]) / (y1[out] - y0[out])
    k = int(np.argmin(np.where(np.isfinite(t), t, np.inf)))
    return int(out[k]), bool(above[k])


def _lex_compare(levels: list[StackedLevel], a: np.ndarray, b: np.ndarray) -> int:
    """−1 if ``a`` is lexicographically better than ``b`` (per-level ‖w_k‖², exact residuals),
    +1 if worse, 0 if no level differs by more than ``LAST_PLACE_FRACTION`` (1e-2) of one
    unit in the last place of the level's rows (``(LAST_PLACE_FRACTION · eps · ‖J_k‖ · ‖ẏ‖)²``)
    nor by more than ``TIE_FRACTION`` (0.1) of the exactness criterion: below the first a
    difference is the rounding of ``ẏ`` itself, below the second no criterion sees it, and
    neither must decide before a real difference at a lower level."""
    scale = float(np.linalg.norm(b))
    return lex_order(levels, level_values(levels, a), level_values(levels, b), scale)


def _no_level_worse(levels: list[StackedLevel], x, candidate, num: CascadeNumerics) -> bool:
    """Is ``candidate`` lexicographically no worse than ``x`` (per-level ‖w_k‖², exact
    residuals; a level better beyond round-off decides for it, one worse decides against)?"""
    for level in levels:
        a, b = level_value(level, candidate), level_value(level, x)
        # round-off: relative, and that of representing ẏ (a level at 0 reads 1e-31 or 1e-33)
        resolution = x.size * np.finfo(float).eps * level.norm * float(np.linalg.norm(x))
        slack = num.lstsq_rcond * max(a, b) + resolution * resolution  # inf, not raise
        if a > b + slack:
            return False
        if a < b - slack:
            return True
    return True


def _held_step(H, r_h, n, num):
    if H.shape[0] == 0:
        return np.zeros(n), np.eye(n)
    U, sv, Vt = np.linalg.svd(H, full_matrices=True)
    rank = numerical_rank(sv, num.rank_tol)
    step = Vt[:rank].T @ ((U[:, :rank].T @ r_h) / sv[:rank]) if rank else np.zeros(n)
    return step, Vt[rank:].T
