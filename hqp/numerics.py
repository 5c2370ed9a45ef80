"""Every tolerance of the cascaded QP in one frozen settings object (docs/numerics.md).

``CascadeQP(backend, numerics=CascadeNumerics(...))`` sets them per solver. All tolerances are
*relative*: a test on a row compares against the row's own scale (its norm times ‖ẏ‖; bounds do
not enter it), and a rank decision compares singular values of row-normalised matrices, so that
multiplying a task's rows and bounds by 10⁶ changes no decision. The numpy cascade and the
compiled kernel apply the same rules (docs/numerics.md §2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .errors import ConfigurationError


@dataclass(frozen=True)
class CascadeNumerics:
    """Tolerances of the cascade (docs/numerics.md explains each one and why it has its value).

    Attributes:
        rank_tol: a singular value of a row-normalised matrix below ``rank_tol · σ_max`` is
            treated as zero (that direction is dropped, and the level says so in
            ``Solution.dropped``).
        roundoff_tol: singular values below ``roundoff_tol · σ_max`` are round-off of an exact
            zero; only those between ``roundoff_tol`` and ``rank_tol`` count as *dropped*.
        active_tol: an inequality row whose slack exceeds ``active_tol`` times its scale is
            pinned as an equality for lower levels; below that it stays an inequality.
        feasibility_tol: relative violation of a row accepted as feasible (closed-form test,
            certificates).
        parallel_tol: locked unit rows closer than this (``‖m_i ∓ m_j‖``) are merged into one
            row before a backend sees them (a degenerate pair makes active-set backends fail).
        stationarity_tol: relative KKT stationarity residual that certifies a level optimum.
        polish_active_tols: distances to a bound (relative) under which a backend's answer is
            taken to reveal an active row; tried in turn until the guess is certified.
        lstsq_rcond: pivots of a least-squares QR below ``lstsq_rcond · |R₀₀|`` are round-off
            (rows of norm 1e-6 next to rows of norm 1e6 stay well above it); so is an objective
            gain below ``lstsq_rcond`` relative (releasing a held row by the objective).
        max_active_set_iterations: iteration cap of hqp's own active-set solver (per variable
            and row; it is finite with Bland's rule, the cap only guards against round-off).
    """

    rank_tol: float = 1e-9
    roundoff_tol: float = 1e-13
    active_tol: float = 1e-9
    feasibility_tol: float = 1e-12
    parallel_tol: float = 1e-12
    stationarity_tol: float = 1e-9
    polish_active_tols: tuple[float, ...] = (1e-9, 1e-7, 1e-5, 1e-3)
    lstsq_rcond: float = 1e-14
    max_active_set_iterations: int = 20

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            if not values or not all(_positive_number(v) for v in values):
                raise ConfigurationError(
                    f"CascadeNumerics.{f.name} must be a finite number > 0 "
                    f"(or a non-empty tuple of them), got {value!r}"
                )
        if self.roundoff_tol > self.rank_tol:
            raise ConfigurationError(
                f"CascadeNumerics.roundoff_tol ({self.roundoff_tol:g}) must not exceed "
                f"rank_tol ({self.rank_tol:g})"
            )
        if not isinstance(self.max_active_set_iterations, int):
            raise ConfigurationError("CascadeNumerics.max_active_set_iterations must be an int")


def _positive_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def numerical_rank(s, rank_tol: float) -> int:
    """Singular values ``s`` (descending) of unit rows above ``rank_tol · max(1, s₀)``: the
    cascade's rank decision (the reference is the rows' own scale 1, docs/numerics.md §1)."""
    return int((s > rank_tol * max(1.0, float(s[0]))).sum()) if s.size else 0


#: The defaults every solver uses unless told otherwise.
DEFAULT_NUMERICS = CascadeNumerics()

#: The kernel hands its answer to the numpy cascade (which refines it with exactly rounded
#: residuals, docs/numerics.md §2 step 10) when rounding ``ẏ``, amplified by the conditioning
#: of the kernel's factorizations, can move some row's value by more than this, in the row's
#: own units (``κ · eps · |J_i|·|ẏ|``, ``κ`` estimated by the smallest kept pivot of unit
#: rows): a tenth of the residual 1e-5 whose square is the exactness criterion's 1e-10
#: absolute. The kernel has no refinement; a row of norm 1e6 at ‖ẏ‖ = 8e5 (``eps · |J_i|·|ẏ|``
#: = 1.8e-4) came out with a level at 8.5e-10 for an optimum of 0 (fuzz ``scaled``
#: 4242012733), and near-singular rows (κ ~ 1e6) at ‖ẏ‖ = 8e5 with its answer 1e-3 from the
#: optimum (``near-singular`` 1226004165). Missions' answers are ~1e-16.
ROUNDING_HANDOVER = 1e-6

#: Units of a row's own rounding (``eps · |J_i|·|ẏ|``) within which the slack of an inequality
#: row that the kernel's working set holds in a least-squares piece (below ``l`` or above
#: ``u``) has no readable sign. That slack is the row's multiplier (``λ_i = ‖J_i‖² · w_i`` up
#: to the level's other terms): on a level that keeps a residual elsewhere, a heavy row pushed
#: against its bound by light rows has ``|w_i|`` below its rounding, and the kernel's
#: certificate, which reads the sign there, accepts either bound. The kernel then hands the
#: hierarchy to the numpy cascade, whose certificate takes the multipliers from the other rows'
#: gradient in Jacobi-scaled variables (docs/numerics.md §5a): fuzz ``scaled`` 2026006841, a
#: level-1 row of norm 1.5e3 held at its lower bound with slack 2.3e-13 (its rounding 2.6e-13),
#: the optimum at its upper; the level read 1.9e-11 for 8.6e-12 and level 2 was off 3.7×.
#: Four: the rounding of the row's value, of its bound and of the slack's subtraction, with
#: room.
SIGN_ROUNDINGS = 4.0

#: Units of a row's own rounding (``eps · |a|·|ẏ|``) by which the refinement
#: (:func:`hqp.refine._onto_met_rows`) aims inside a bound, so that rounding ``ẏ`` to double
#: keeps the row on the inside.
INWARD_ROUNDINGS = 4.0

#: Rows a refinement step (:mod:`hqp.refine`) may add to the held set, one at a time, when its
#: correction leaves a met row: the structure read off the answer at ``feasibility_tol`` misses
#: a row that the exact optimum holds (``scaled`` 2026006923: a level-1 row 2.5e-6 inside its
#: bound in the answer, on it in the 50-digit optimum; level 2 was 4.8e-9 high, so level 3
#: 1.4e-8). The same count bounds the met rows that the last, inward step
#: (:func:`hqp.refine._onto_met_rows`) pushes out and then aims inside too (``scaled``
#: 2213006725 on osqp: one, pushed out by 4e-14).
MAX_ADDED_HOLDS = 4

#: Fraction of one unit in the last place of a level's rows (``eps · ‖J_k‖ · ‖ẏ‖``) below which
#: two exactly evaluated values of the level's ‖w_k‖² (the squares of such fractions) are
#: taken as equal by the refinement's comparisons of candidates (:mod:`hqp.refine`): below it
#: a difference is the rounding of ``ẏ`` itself, and must not decide before a real difference
#: at a lower level. A level 1.2e-9 above its optimum of 0 on rows of norm 1.9e6 at ‖ẏ‖ = 1.6e5
#: is a quarter of one such unit squared, and real (fuzz ``scaled`` 2026006082).
LAST_PLACE_FRACTION = 1e-2

#: The exactness criterion hqp is held to (issue #8, tests/fuzz_cases.py has its own copy, the
#: judge's): a level's ‖w_k‖² within ``EXACT_RTOL`` relative or ``EXACT_ATOL`` absolute of the
#: level's optimum.
EXACT_RTOL = 1e-8
EXACT_ATOL = 1e-10

#: Fraction of that criterion under which the refinement's lexicographic comparison of two
#: candidates (:mod:`hqp.level_order`) takes a level's two values as equal, so that a
#: lower level decides. Rows of norm 3e5 and 4.3e6 at ‖ẏ‖ = 1.4e5 (levels 0 and 1) move by
#: 6e-6 and 6.4e-5 per unit in the last place: a second refinement step took level 0 from
#: 5.6e-13 to 1.2e-13, which no criterion sees, and level 1 from 3.9e-11 to 1.25e-10, past it
#: (optimum 0 for both; fuzz ``scaled`` 1226004268). A tenth: a level can get worse by at most
#: that much per comparison, and the refinement makes at most three.
TIE_FRACTION = 0.1

#: Least-squares refinements of a level's multipliers in the polish of large residuals
#: (:mod:`hqp.free_gradient`), each against ``Jᵀr − Cᵀλ`` evaluated with error-free
#: products: the first least squares leaves ``eps · ‖Jᵀr‖`` (8.8e5 · eps on ``near-singular``
#: 1228004169) of the balanced part in the free gradient, each refinement divides it by about
#: ``1 / (κ(C) · eps)``; three bring it below the free gradient's own rounding there.
MULTIPLIER_REFINEMENTS = 3

#: The polish of large residuals (:mod:`hqp.free_gradient`) gives up when a level's step is
#: longer than this many times the floor it corrects (``eps · ‖r‖ / σ_min``): such a step is
#: not a correction at the floor, the structure read off is not the answer's. 1e3: the floor
#: is an estimate (normwise, ``σ_min`` of the level's rows in its free space).
POLISH_STEP_FLOORS = 1e3

#: Units of a row's own rounding (``eps · (|a|·|ẏ| + |t|)``) within which its residual is the
#: rounding of ``ẏ``, not a residual (:func:`hqp.exact.within_rounding`). The polish of large
#: residuals (:mod:`hqp.free_gradient`) acts only on a level with some row beyond it: one met
#: to its rounding has only round-off, and polishing it moved a light row off its target
#: (``scaled`` 1238004208). The search of the last places (:mod:`hqp.last_place`) cancels only
#: rows within it: cancelling a row of an unmet level (2.1e12) moved ``ẏ₅`` 4.5e8 units, and
#: level 5 came out 4.7e-8 relative below its optimum (``scaled`` 1242004183). The polish also
#: reads its free gradient along a singular direction only beyond that many units of the
#: projection's own rounding (``eps · ‖Zᵀg‖``, :func:`hqp.free_gradient._readable`; ``scaled``
#: 1243004331). Four, as ``SIGN_ROUNDINGS``: the rounding of the row's value, of its target
#: and of their difference, with room.
RESIDUAL_ROUNDINGS = 4.0

#: Sweeps of the search among the doubles next to the refined answer (:mod:`hqp.last_place`)
#: over the heavy rows left off their targets. On the seven cases of fresh seed 1226 it
#: reached (docs/numerics.md §6) one sweep met every level a search can; the second retries
#: the rows that the first one's moves put off again, and stops where it moves nothing.
LAST_PLACE_SWEEPS = 2

#: Units in the last place each component may move in the search of two components at once
#: (:mod:`hqp.last_place_pairs`): the fuzz cases it meets (``scaled`` 1230003776, 1233004393,
#: 2213006724) need at most 5 (a search to 6 units met each; ±6 is 168 moves per pair).
PAIR_MOVE_UNITS = 6

#: Rounds of that search, each from the point the previous one kept.
PAIR_MOVE_ROUNDS = 2

#: Best-ranked candidates of one round whose exact level values are checked: the prediction is
#: linear and exact but for rounding (and a component crossing a power of 2), so the first
#: nearly always confirms; a few more for when it does not.
PAIR_MOVE_CHECKS = 4

#: Largest stack (variables) on which the search of the last places also moves every
#: component at once (:mod:`hqp.last_place_box`), and the most moves its box may hold: at
#: 4 variables a box of ±6 units (13⁴ = 28 561 moves; ``scaled`` 1239004310 needs
#: (5, −3, 6, −5)), at 9 one of ±1 (19 683). Beyond 9 variables a box of ±1 would exceed the
#: budget and the box adds nothing the pairs do not reach on such stacks in the fuzz classes.
BOX_MOVE_VARIABLES = 9
BOX_MOVE_BUDGET = 30_000
