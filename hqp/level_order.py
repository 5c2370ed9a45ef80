"""Comparing two answers level by level: each level's ``‖w_k‖²`` evaluated exactly, and the
band under which two values of a level are equal (docs/numerics.md §2 step 10, §3)."""

from __future__ import annotations

import numpy as np

from .exact import exact_interval_residuals, level_value_difference, within_rounding
from .hierarchy import StackedLevel
from .numerics import EXACT_ATOL, EXACT_RTOL, LAST_PLACE_FRACTION, TIE_FRACTION


def level_value(level: StackedLevel, x: np.ndarray) -> float:
    """The level's ``‖w_k‖²`` at ``x``, its residuals evaluated exactly (exact_residuals)."""
    w = exact_interval_residuals(level.J, x, level.lower, level.upper)
    return float(w @ w)


def level_values(levels: list[StackedLevel], x: np.ndarray) -> list[float]:
    """Every level's ``‖w_k‖²`` at ``x``, residuals evaluated exactly (:func:`level_value`)."""
    return [level_value(level, x) for level in levels]


def at_its_rounding(level: StackedLevel, x: np.ndarray) -> bool:
    """Is every row of the level within its rounding at ``x`` (exact interval residual within
    :func:`hqp.exact.within_rounding` of the bound it leaves)? Then ``‖w_k‖²`` is the rounding
    of ``ẏ``, and a smaller value elsewhere is no better answer."""
    w = exact_interval_residuals(level.J, x, level.lower, level.upper)
    target = np.where(w < 0, level.lower, np.where(w > 0, level.upper, 0.0))
    return bool(within_rounding(level.J, x, target, w).all())


def lex_order(levels: list[StackedLevel], fa, fb, scale: float) -> int:
    """:func:`_lex_compare` on level values already evaluated (``scale``: ``‖ẏ‖`` of ``b``)."""
    for level, a, b in zip(levels, fa, fb, strict=True):
        band = rounding_band(level, scale)
        if abs(a - b) > tie(band, a, b):
            return -1 if a < b else 1
    return 0


def reading_order(levels: list[StackedLevel], a: np.ndarray, b: np.ndarray, scale: float) -> int:
    """:func:`lex_order` of ``a`` and ``b`` with ties only within the rounding band, each
    level's difference evaluated to double-double accuracy
    (:func:`hqp.exact.level_value_difference`), not as the difference of two rounded values."""
    for level in levels:
        d = level_value_difference(level.J, a, b, level.lower, level.upper)
        if abs(d) > rounding_band(level, scale):
            return -1 if d < 0 else 1
    return 0


def better_nowhere_worse(levels: list[StackedLevel], fa, fb, scale: float):
    """Is some level of ``fa`` better than ``fb`` beyond a tie, and none worse beyond one?
    (No trade of one level for another: the comparison of the moves in the last places.)

    ``fa`` may hold many candidates (one row each, levels along the last axis): the answer is
    then one per candidate."""
    fa, fb = np.asarray(fa, dtype=float), np.asarray(fb, dtype=float)
    band = tie(bands(levels, scale), fa, fb)
    return ~np.any(fa > fb + band, axis=-1) & np.any(fa < fb - band, axis=-1)


def visibly_better(levels: list[StackedLevel], fa, fb, scale: float):
    """Is ``fa`` lexicographically better than ``fb`` at a level where the exactness criterion
    itself sees the difference (``b − a > EXACT_ATOL + EXACT_RTOL · a``: ``b`` could not be
    within the criterion of an optimum at ``a``), no level above it worse beyond a tie? Then
    the lower levels may lose: that level comes first. A smaller gain is no reason to trade
    (fuzz ``scaled`` 1227003870: level 2 5.2e-11 → 0, both 0 to the criterion, for level 5
    1.2e-12 → 1e-7); a visible one is (``scaled`` 1230003776: level 1 7.3e-10 → 5.7e-11, the
    rounded optimum's, for levels 6 and 7 within their criterion or beyond double precision).
    Broadcasts over candidates as :func:`better_nowhere_worse`."""
    fa, fb = np.asarray(fa, dtype=float), np.asarray(fb, dtype=float)
    worse = fa > fb + tie(bands(levels, scale), fa, fb)
    visible = fb - fa > EXACT_ATOL + EXACT_RTOL * fa
    return _first(visible) < _first(worse)


def improves(levels: list[StackedLevel], fa, fb, scale: float):
    """Is a point of level values ``fa`` one to move to from ``fb``: better somewhere and
    nowhere worse (beyond ties), or :func:`visibly_better`? The test of the moves in the last
    places (:mod:`hqp.last_place`). Broadcasts over candidates as :func:`better_nowhere_worse`."""
    return better_nowhere_worse(levels, fa, fb, scale) | visibly_better(levels, fa, fb, scale)


def _first(mask: np.ndarray):
    """Index of the first true entry along the last axis (its length where there is none)."""
    return np.where(mask.any(axis=-1), mask.argmax(axis=-1), mask.shape[-1])


def bands(levels: list[StackedLevel], scale: float) -> np.ndarray:
    """Every level's :func:`rounding_band`."""
    return np.array([rounding_band(level, scale) for level in levels], dtype=float)


def tie(band, a, b):
    """The band under which two values of a level's ‖w_k‖² are equal: the rounding of ẏ
    (``band``, :func:`rounding_band`) or a tenth of the exactness criterion (elementwise)."""
    return np.maximum(band, TIE_FRACTION * (EXACT_ATOL + EXACT_RTOL * np.minimum(a, b)))


def rounding_band(level: StackedLevel, scale: float) -> float:
    """``(LAST_PLACE_FRACTION · eps · ‖J_k‖ · ‖ẏ‖)²``: below it a change of the level's ‖w_k‖²
    is the rounding of ẏ itself (``scale``: ``‖ẏ‖``)."""
    ulp = LAST_PLACE_FRACTION * np.finfo(float).eps * level.norm * scale
    return ulp * ulp
