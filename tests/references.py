"""Independent reference solvers for the hqp test suite.

Nothing here imports :mod:`hqp`: these are the oracles the library is checked against, written
from the mathematics (docs/icat.md and docs/cascade.md) with numpy/scipy only.

* :func:`nullspace_recursion` -- the closed-form pseudo-inverse nullspace recursion for
  equality-only stacks, ``x_k = x_{k-1} + (J_k P_{k-1})^+ (b_k - J_k x_{k-1})``,
  ``P_k = P_{k-1} - (J_k P_{k-1})^+ (J_k P_{k-1})`` with SVD rank decisions. Its result is the
  unique minimum-norm lexicographic solution.
* :func:`nullspace_basis_cascade` -- a second, differently computed equality oracle
  (orthonormal nullspace bases), used to cross-check the first.
* :func:`lexicographic_enumeration` -- an exact oracle for small mixed equality/inequality
  stacks by active-set enumeration (see its docstring for why it is exact).
* :func:`kkt_certificate` -- checks a level's optimality through its KKT conditions (NNLS on
  the multipliers); an independent certificate for the enumeration.
* :func:`parse_lexls` -- a parser for the LexLS ``.dat`` format.
* :func:`daqp_hierarchical` -- a thin call of DAQP's own hierarchical least-squares mode
  (a third-party solver, *not* an oracle; see ``test_cascade.py``).
* ``spec_*`` -- a literal transcription of docs/icat.md (iCAT), for randomised comparisons.
* random problem generators with fixed seeds.

A "level" given to the references is a tuple ``(A, lower, upper)``: rows ``A`` (m x n) and
bounds (``-inf``/``+inf`` for a free side; ``lower == upper`` is an equality row). The slack of a
row at ``x`` is ``a.x - clip(a.x, lower, upper)`` (for an equality row ``a.x - target``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

# --------------------------------------------------------------------------------------------
# Common helpers
# --------------------------------------------------------------------------------------------

#: Relative tolerance of every SVD rank decision in this module: a singular value counts as
#: zero when it is below RANK_RTOL * max(1, largest singular value). The generators keep every
#: structurally non-zero singular value above ~1e-2, and structural zeros come out ~1e-15, so
#: the decision is never borderline.
RANK_RTOL = 1e-9


@dataclass
class RefSolution:
    """What a reference returns: the unique x and, per level, the slack rows and ||w_k||^2."""

    x: np.ndarray
    slacks: list[np.ndarray]
    residuals: list[float]
    info: dict = field(default_factory=dict)


def slack(A: np.ndarray, lower: np.ndarray, upper: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Slack rows ``A x - clip(A x, lower, upper)`` (equality rows: ``A x - target``)."""
    y = A @ x
    return y - np.clip(y, lower, upper)


def level_residuals(levels, x) -> list[float]:
    """||w_k||^2 of every level at x."""
    return [float(np.sum(slack(A, lo, hi, x) ** 2)) for A, lo, hi in levels]


def as_bounds(level) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack a level given as task objects (anything with ``J``, ``lower``, ``upper``)."""
    A = np.vstack([np.atleast_2d(np.asarray(t.J, dtype=float)) for t in level])
    lo = np.concatenate(
        [np.broadcast_to(np.asarray(t.lower, float), (t.J.shape[0],)) for t in level]
    )
    hi = np.concatenate(
        [np.broadcast_to(np.asarray(t.upper, float), (t.J.shape[0],)) for t in level]
    )
    return A, lo.copy(), hi.copy()


def equality_level(J, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    J = np.atleast_2d(np.asarray(J, dtype=float))
    b = np.asarray(b, dtype=float).reshape(-1)
    return J, b.copy(), b.copy()


def _svd_rank(s: np.ndarray) -> int:
    if s.size == 0:
        return 0
    return int(np.sum(s > RANK_RTOL * max(1.0, s[0])))


def pinv_svd(M: np.ndarray) -> tuple[np.ndarray, int]:
    """Moore-Penrose pseudo-inverse by SVD with the module's rank decision; returns (M+, rank)."""
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    r = _svd_rank(s)
    return (Vt[:r].T / s[:r]) @ U[:, :r].T, r


def _top_sv(M: np.ndarray) -> float:
    s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(1)
    return float(s[0]) if s.size and s[0] > 0 else 1.0


def null_basis(M: np.ndarray, n: int) -> np.ndarray:
    """Orthonormal basis (n x d) of the nullspace of M (M may have zero rows)."""
    if M.shape[0] == 0:
        return np.eye(n)
    _, s, Vt = np.linalg.svd(M, full_matrices=True)
    r = _svd_rank(s)
    return Vt[r:].T


def rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    return _svd_rank(np.linalg.svd(M, compute_uv=False))


# --------------------------------------------------------------------------------------------
# (a) Equality stacks: closed-form nullspace recursion and a second equality oracle
# --------------------------------------------------------------------------------------------


def nullspace_recursion(eq_levels) -> RefSolution:
    """Pseudo-inverse nullspace recursion for levels ``[(J_k, b_k), ...]`` (equalities only).

    With orthogonal projectors P_k every increment lies in range(P_{k-1}) and in the row space
    of the stack, so the final x is orthogonal to the last nullspace: it is the unique
    minimum-norm lexicographic solution, and ``||J_k x - b_k||^2`` is each level's optimum.
    """
    J0 = np.atleast_2d(np.asarray(eq_levels[0][0], dtype=float))
    n = J0.shape[1]
    x = np.zeros(n)
    P = np.eye(n)
    ranks = []
    min_sv = []
    for J, b in eq_levels:
        J = np.atleast_2d(np.asarray(J, dtype=float))
        b = np.asarray(b, dtype=float).reshape(-1)
        JP = J @ P
        s = np.linalg.svd(JP, compute_uv=False)
        JPp, r = pinv_svd(JP)
        ranks.append(r)
        min_sv.append(float(s[r - 1]) if r else np.inf)
        x = x + JPp @ (b - J @ x)
        P = P - JPp @ JP
        P = 0.5 * (P + P.T)  # keep it symmetric against round-off
    slacks = [np.atleast_2d(J) @ x - np.asarray(b, float).reshape(-1) for J, b in eq_levels]
    return RefSolution(
        x=x,
        slacks=slacks,
        residuals=[float(w @ w) for w in slacks],
        info={"projected_ranks": ranks, "min_nonzero_singular_value": min_sv},
    )


def nullspace_basis_cascade(eq_levels) -> RefSolution:
    """Second equality oracle: x = x0 + Z z with Z an orthonormal nullspace basis per level.

    Each level solves ``min_z ||J_k (x0 + Z z) - b_k||`` by ``lstsq`` and shrinks Z to the
    nullspace of ``J_k Z``; the minimum-norm x is finally obtained by removing x's component
    in the last nullspace. Shares no code path with :func:`nullspace_recursion` beyond SVD.
    """
    n = np.atleast_2d(eq_levels[0][0]).shape[1]
    x = np.zeros(n)
    Z = np.eye(n)
    for J, b in eq_levels:
        J = np.atleast_2d(np.asarray(J, dtype=float))
        b = np.asarray(b, dtype=float).reshape(-1)
        if Z.shape[1] == 0:
            continue
        JZ = J @ Z
        z = np.linalg.lstsq(JZ, b - J @ x, rcond=RANK_RTOL * max(1.0, 1.0 / _top_sv(JZ)))[0]
        x = x + Z @ z
        Z = Z @ null_basis(JZ, Z.shape[1])
    x = x - Z @ (Z.T @ x)
    slacks = [np.atleast_2d(J) @ x - np.asarray(b, float).reshape(-1) for J, b in eq_levels]
    return RefSolution(x=x, slacks=slacks, residuals=[float(w @ w) for w in slacks])


# --------------------------------------------------------------------------------------------
# (c) Exact oracle for small mixed stacks: active-set enumeration
# --------------------------------------------------------------------------------------------


def _eq_constrained_lsq(M, c, E, e, n, tol):
    """A minimiser of ||M x - c||^2 s.t. E x = e (None if E x = e is inconsistent)."""
    if E.shape[0]:
        Ep, _ = pinv_svd(E)
        xp = Ep @ e
        if np.linalg.norm(E @ xp - e) > tol * (1.0 + np.linalg.norm(e)):
            return None
        Z = null_basis(E, n)
    else:
        xp = np.zeros(n)
        Z = np.eye(n)
    if M.shape[0] == 0 or Z.shape[1] == 0:
        return xp
    MZp, _ = pinv_svd(M @ Z)  # absolute-scale rank decision (M Z may be ~1e-17, i.e. zero)
    return xp + Z @ (MZp @ (c - M @ xp))


def _feasible(x, E, e, G, glo, ghi, tol):
    if E.shape[0] and np.any(np.abs(E @ x - e) > tol * (1.0 + np.abs(e))):
        return False
    if G.shape[0]:
        y = G @ x
        with np.errstate(invalid="ignore"):
            if np.any(y < glo - tol * (1.0 + np.abs(np.where(np.isfinite(glo), glo, 0.0)))):
                return False
            if np.any(y > ghi + tol * (1.0 + np.abs(np.where(np.isfinite(ghi), ghi, 0.0)))):
                return False
    return True


def _active_choices(glo, ghi):
    """Per constraint row the list of modes: None (inactive) / 'lo' / 'hi' (finite sides)."""
    opts = []
    for lo, hi in zip(glo, ghi, strict=True):
        o = [None]
        if np.isfinite(lo):
            o.append("lo")
        if np.isfinite(hi) and hi != lo:
            o.append("hi")
        opts.append(o)
    return opts


def lexicographic_enumeration(levels, *, tol: float = 1e-9, zero_tol: float = 1e-9) -> RefSolution:
    """Exact lexicographic solution of a small mixed stack ``[(A_k, lower_k, upper_k), ...]``.

    Level k minimises f_k(x) = sum over its rows of dist^2(a.x, [l, u]) over the polyhedron
    C_{k-1} of the higher levels locked at their (unique) optimal slack: a row with slack
    w != 0 becomes the equality ``a.x = bound + w``; a row with w = 0 the inequality
    ``l <= a.x <= u``. The last level minimises ||x||^2 over C_p.

    Why enumeration is exact: on each region S where every current inequality row is in a fixed
    state (below l, inside, above u) f_k equals a quadratic ||M_S x - c_S||^2. The optimal set
    X* ∩ S is a polyhedron (M_S x is the same for all its points) and, restricted to the row
    space of the stack, has a vertex x*. By Carathéodory the KKT multipliers of x* can be
    supported on linearly independent active rows; completing them to full rank with further
    active rows gives an active set whose equality-constrained least squares has x* as its
    solution (unique modulo the common nullspace of all rows). The enumeration visits every
    (term choice, independent active set) pair, keeps the candidates feasible for C_{k-1} and
    takes the smallest true f_k: every feasible candidate has f_k >= f_k*, and x* is among
    them. The final minimum-norm level is handled the same way (x* = pinv of its active rows).
    """
    A0 = np.atleast_2d(levels[0][0])
    n = A0.shape[1]
    E = np.zeros((0, n))
    e = np.zeros(0)
    G = np.zeros((0, n))
    glo = np.zeros(0)
    ghi = np.zeros(0)
    slacks: list[np.ndarray] = []
    residuals: list[float] = []
    candidates_tried = 0
    for A, lo, hi in levels:
        A = np.atleast_2d(np.asarray(A, dtype=float))
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        eq = lo == hi
        Aeq, beq = A[eq], lo[eq]
        Ain, lin, hin = A[~eq], lo[~eq], hi[~eq]
        rE = rank(E)
        max_active = n - rE
        # modes of the current inequality rows: none / term-lo / term-hi / at-lo / at-hi
        cur_opts = []
        for lv, hv in zip(lin, hin, strict=True):
            o = ["none"]
            if np.isfinite(lv):
                o += ["term-lo", "at-lo"]
            if np.isfinite(hv):
                o += ["term-hi", "at-hi"]
            cur_opts.append(o)
        lock_opts = _active_choices(glo, ghi)
        best_x, best_f = None, np.inf
        for lock_modes in itertools.product(*lock_opts):
            n_lock_act = sum(m is not None for m in lock_modes)
            if n_lock_act > max_active:
                continue
            for cur_modes in itertools.product(*cur_opts):
                n_act = n_lock_act + sum(m.startswith("at") for m in cur_modes)
                if n_act > max_active:
                    continue
                act_rows, act_vals = [], []
                for i, m in enumerate(lock_modes):
                    if m is not None:
                        act_rows.append(G[i])
                        act_vals.append(glo[i] if m == "lo" else ghi[i])
                term_rows, term_vals = list(Aeq), list(beq)
                for i, m in enumerate(cur_modes):
                    if m == "at-lo":
                        act_rows.append(Ain[i])
                        act_vals.append(lin[i])
                    elif m == "at-hi":
                        act_rows.append(Ain[i])
                        act_vals.append(hin[i])
                    elif m == "term-lo":
                        term_rows.append(Ain[i])
                        term_vals.append(lin[i])
                    elif m == "term-hi":
                        term_rows.append(Ain[i])
                        term_vals.append(hin[i])
                Eall = np.vstack([E] + [r[None] for r in act_rows]) if act_rows else E
                eall = np.concatenate([e, act_vals]) if act_rows else e
                if act_rows and rank(Eall) < rE + len(act_rows):
                    continue  # dependent active rows: covered by a smaller independent set
                M = np.array(term_rows).reshape(-1, n)
                c = np.array(term_vals, dtype=float)
                candidates_tried += 1
                x = _eq_constrained_lsq(M, c, Eall, eall, n, tol)
                if x is None or not _feasible(x, E, e, G, glo, ghi, tol):
                    continue
                f = float(np.sum(slack(A, lo, hi, x) ** 2))
                if f < best_f:
                    best_f, best_x = f, x
        if best_x is None:  # cannot happen for a consistent stack
            raise RuntimeError("enumeration found no feasible candidate")
        w = slack(A, lo, hi, best_x)
        slacks.append(w)
        residuals.append(best_f)
        # lock this level at its optimal slack
        new_E, new_e, new_G, new_lo, new_hi = [E], [e], [G], [glo], [ghi]
        for i in range(A.shape[0]):
            if eq[i]:
                new_E.append(A[i][None])
                new_e.append([lo[i] + w[i]])
            elif abs(w[i]) > zero_tol:
                bound = lo[i] if w[i] < 0 else hi[i]
                new_E.append(A[i][None])
                new_e.append([bound + w[i]])
            else:
                new_G.append(A[i][None])
                new_lo.append([lo[i]])
                new_hi.append([hi[i]])
        E, e = np.vstack(new_E), np.concatenate(new_e)
        G, glo, ghi = np.vstack(new_G), np.concatenate(new_lo), np.concatenate(new_hi)
    # final level: minimum-norm x over the locked polyhedron
    rE = rank(E)
    best_x, best_norm = None, np.inf
    for modes in itertools.product(*_active_choices(glo, ghi)):
        act = [(G[i], glo[i] if m == "lo" else ghi[i]) for i, m in enumerate(modes) if m]
        if len(act) > n - rE:
            continue
        Eall = np.vstack([E] + [r[None] for r, _ in act]) if act else E
        eall = np.concatenate([e, [v for _, v in act]]) if act else e
        if act and rank(Eall) < rE + len(act):
            continue
        if Eall.shape[0]:
            Ep, _ = pinv_svd(Eall)
            x = Ep @ eall
            if np.linalg.norm(Eall @ x - eall) > tol * (1.0 + np.linalg.norm(eall)):
                continue
        else:
            x = np.zeros(n)
        if not _feasible(x, E, e, G, glo, ghi, tol):
            continue
        nx = float(x @ x)
        if nx < best_norm:
            best_norm, best_x = nx, x
    if best_x is None:
        raise RuntimeError("enumeration found no feasible minimum-norm point")
    return RefSolution(
        x=best_x,
        slacks=[slack(A, lo, hi, best_x) for A, lo, hi in levels],
        residuals=residuals,
        info={"candidates": candidates_tried, "level_slacks_at_level_optimum": slacks},
    )


def level_error(got: float, ref: float) -> float:
    """The suite's error measure: |got - ref| / (1 + |ref|) (pass when <= 1e-6)."""
    return abs(float(got) - float(ref)) / (1.0 + abs(float(ref)))


def kkt_certificate(levels, x, k: int, *, active_tol: float = 1e-8) -> float:
    """Relative KKT stationarity residual of level k (0-based) at x; ~0 certifies optimality.

    Level k minimises f(x) = ||w_k(x)||^2 over the higher levels locked at their slacks at x
    (which must themselves be optimal). Stationarity: grad f = 2 A_k^T w_k must equal
    E^T mu + sum_lo lambda a - sum_hi nu a with mu free and lambda, nu >= 0 over the locked
    rows active at x. Solved as an NNLS; the returned value is ||residual|| / (1 + ||grad||).
    Convexity makes a zero residual sufficient for optimality.
    """
    A, lo, hi = (np.asarray(v, dtype=float) for v in levels[k])
    A = np.atleast_2d(A)
    grad = 2.0 * A.T @ slack(A, lo, hi, x)
    cols = []
    for Aj, lj, hj in levels[:k]:
        Aj = np.atleast_2d(np.asarray(Aj, dtype=float))
        lj, hj = np.asarray(lj, float), np.asarray(hj, float)
        y = Aj @ x
        w = slack(Aj, lj, hj, x)
        for i in range(Aj.shape[0]):
            a = Aj[i]
            if lj[i] == hj[i] or abs(w[i]) > active_tol:
                cols += [a, -a]  # equality (free multiplier)
            else:
                if np.isfinite(lj[i]) and abs(y[i] - lj[i]) <= active_tol * (1 + abs(lj[i])):
                    cols.append(a)
                if np.isfinite(hj[i]) and abs(y[i] - hj[i]) <= active_tol * (1 + abs(hj[i])):
                    cols.append(-a)
    if not cols:
        return float(np.linalg.norm(grad) / (1.0 + np.linalg.norm(grad)))
    C = np.array(cols).T
    _, res = nnls(C, grad, maxiter=50 * C.shape[1])
    return float(res / (1.0 + np.linalg.norm(grad)))


# --------------------------------------------------------------------------------------------
# Problem generators (fixed seeds)
# --------------------------------------------------------------------------------------------


def _orthonormal(rng, n, k):
    Q, _ = np.linalg.qr(rng.standard_normal((n, k)))
    return Q[:, :k]


def rank_deficient_equality_stack(seed: int, kind: str) -> list[tuple[np.ndarray, np.ndarray]]:
    """A 3-level equality stack on 6 variables with controlled rank structure.

    kinds:
      * ``"projected"``: level 2 has 3 rows, two in the span of level 1's rows and one new
        direction, so it loses rank after projection (projected rank 1);
      * ``"dependent"``: a row of level 2 is the sum of two others, targets inconsistent;
      * ``"conflict"``: level 2 asks level 1's rows for other values (projected rank 0 on
        them) plus one free row;
      * ``"empty-null"``: level 1 has 6 independent rows (empty nullspace afterwards);
      * ``"all"``: a mixture (level 3 overdetermined in what remains).
    """
    rng = np.random.default_rng(seed)
    n = 6
    J1 = rng.standard_normal((2, n))
    if kind == "projected":
        C = rng.standard_normal((2, 2))
        new = rng.standard_normal(n)
        J2 = np.vstack([C @ J1, new])
        J3 = rng.standard_normal((4, n))
    elif kind == "dependent":
        R = rng.standard_normal((2, n))
        J2 = np.vstack([R, R[0] + R[1]])
        J3 = rng.standard_normal((3, n))
    elif kind == "conflict":
        J2 = np.vstack([J1, rng.standard_normal(n)])
        J3 = np.vstack([J1[:1] + J2[2:3], rng.standard_normal((3, n))])
    elif kind == "empty-null":
        J1 = rng.standard_normal((6, n))
        J2 = rng.standard_normal((2, n))
        J3 = rng.standard_normal((3, n))
    elif kind == "all":
        R = rng.standard_normal((2, n))
        J2 = np.vstack([J1[0] + R[0], R[0], R[1], R[0] - 2 * R[1]])
        J3 = np.vstack([J1[1], rng.standard_normal((3, n))])
    else:
        raise ValueError(kind)
    levels = []
    for J in (J1, J2, J3):
        levels.append((J, rng.uniform(-1.0, 1.0, J.shape[0])))
    return levels


def random_full_rank_unit_stack(seed: int, n: int = 6, rows=(2, 2, 2)):
    """Equality stack whose rows are unit-norm and whose stacked matrix has full row rank."""
    rng = np.random.default_rng(seed)
    out = []
    for m in rows:
        J = rng.standard_normal((m, n))
        J /= np.linalg.norm(J, axis=1, keepdims=True)
        out.append((J, rng.uniform(-1.0, 1.0, m)))
    return out


def random_mixed_stack(seed: int):
    """A small mixed stack: n in {3, 4}, 2-3 levels, 1-3 inequality rows and 0-1 equality rows
    per level.

    Bounds mix one-sided and two-sided rows; some rows are aligned with a higher level's row
    and, now and then, a level holds a contradictory pair ``a.x <= c`` / ``a.x >= c + d``, so
    that non-zero optimal slacks (and hence rows locked as equalities) occur at every depth.
    Returned as ``[(A, lower, upper), ...]``.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 5))
    p = int(rng.integers(2, 4))
    levels = []
    for _ in range(p):
        m_in = int(rng.integers(1, 4))
        m_eq = int(rng.integers(0, 2))
        A = rng.standard_normal((m_in + m_eq, n))
        lo = np.empty(m_in + m_eq)
        hi = np.empty(m_in + m_eq)
        for i in range(m_in):
            c = rng.uniform(-2.0, 2.0)
            width = rng.uniform(0.0, 1.5)
            kind = rng.integers(0, 3)
            lo[i] = c - width if kind != 1 else -np.inf
            hi[i] = c + width if kind != 2 else np.inf
        for i in range(m_in, m_in + m_eq):
            lo[i] = hi[i] = rng.uniform(-2.0, 2.0)
        if levels and rng.random() < 0.4:  # a row aligned with a higher level's row
            A[0] = levels[-1][0][0] * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)
        if m_in >= 2 and rng.random() < 0.4:  # a contradictory pair within the level
            A[1] = A[0] * rng.uniform(0.5, 2.0)
            c = rng.uniform(-1.0, 1.0)
            lo[0], hi[0] = -np.inf, c
            lo[1], hi[1] = (c + rng.uniform(0.2, 1.0)) * A[1] @ A[0] / (A[0] @ A[0]), np.inf
        levels.append((A, lo, hi))
    return levels


# --------------------------------------------------------------------------------------------
# (d) LexLS test-problem parser
# --------------------------------------------------------------------------------------------


@dataclass
class LexLSLevel:
    kind: str  # "bounds" (ObjType 100) or "general" (ObjType 200)
    A: np.ndarray  # rows (bounds: unit vectors)
    lower: np.ndarray
    upper: np.ndarray
    index: np.ndarray | None = None  # 0-based variable index of each bound row


@dataclass
class LexLSProblem:
    n: int
    levels: list[LexLSLevel]
    guess: np.ndarray
    solution: np.ndarray

    def as_bounds(self):
        return [(lv.A, lv.lower, lv.upper) for lv in self.levels]


def parse_lexls(path) -> LexLSProblem:
    """Parse a LexLS ``.dat`` file (format: tests/data/lexls/README.md)."""
    sections: dict[str, list[list[str]]] = {}
    current = None
    for raw in Path(path).read_text().splitlines():
        line = raw.strip()
        if not line:
            continue
        if line.startswith("#"):
            current = line[1:].strip()
            sections[current] = []
            continue
        if current is not None:
            sections[current].append(line.split())
    n = int(sections["nVar"][0][0])
    n_obj = int(sections["nObj"][0][0])
    n_ctr = [int(v) for v in sections["nCtr"][0]]
    obj_type = [int(v) for v in sections["ObjType"][0]]
    assert len(n_ctr) == n_obj and len(obj_type) == n_obj
    levels = []
    for k in range(n_obj):
        rows = sections[f"OBJECTIVE {k}"]
        assert len(rows) == n_ctr[k], (k, len(rows), n_ctr[k])
        if obj_type[k] == 100:
            idx = np.array([int(r[0]) - 1 for r in rows])
            lo = np.array([float(r[1]) for r in rows])
            hi = np.array([float(r[2]) for r in rows])
            A = np.zeros((len(rows), n))
            A[np.arange(len(rows)), idx] = 1.0
            levels.append(LexLSLevel("bounds", A, lo, hi, idx))
        elif obj_type[k] == 200:
            vals = np.array([[float(v) for v in r] for r in rows])
            assert vals.shape[1] == n + 3, vals.shape
            levels.append(LexLSLevel("general", vals[:, :n], vals[:, n], vals[:, n + 1]))
        else:
            raise ValueError(f"unknown ObjType {obj_type[k]}")
    guess = np.array([float(r[0]) for r in sections["SolGuess"]])
    solution = np.array([float(r[0]) for r in sections["Solution"]])
    assert guess.shape == (n,) and solution.shape == (n,)
    return LexLSProblem(n=n, levels=levels, guess=guess, solution=solution)


# --------------------------------------------------------------------------------------------
# (e) DAQP's own hierarchical mode (a third-party solver, not an oracle)
# --------------------------------------------------------------------------------------------


def daqp_hierarchical(levels, **settings):
    """Solve a stack ``[(A, lower, upper), ...]`` with DAQP's hierarchical LS mode.

    ``daqp.solve(None, None, A, bupper, blower, sense, break_points)``: with H and f absent and
    ``break_points`` the cumulative row counts of the levels, DAQP solves the lexicographic
    least-squares problem of the stacked rows. Returns ``(x, exitflag)``.
    """
    import daqp

    A = np.ascontiguousarray(np.vstack([np.atleast_2d(a) for a, _, _ in levels]), dtype=float)
    lo = np.concatenate([np.asarray(v, float) for _, v, _ in levels])
    hi = np.concatenate([np.asarray(v, float) for _, _, v in levels])
    big = 1e30
    lo = np.ascontiguousarray(np.where(np.isfinite(lo), lo, -big))
    hi = np.ascontiguousarray(np.where(np.isfinite(hi), hi, big))
    sense = np.zeros(lo.size, dtype=np.intc)
    bp = np.ascontiguousarray(
        np.cumsum([np.atleast_2d(a).shape[0] for a, _, _ in levels]), dtype=np.intc
    )
    x, _, exitflag, _ = daqp.solve(None, None, A, hi, lo, sense, bp, **settings)
    return np.asarray(x, dtype=float), int(exitflag)


# --------------------------------------------------------------------------------------------
# docs/icat.md transcription (iCAT), for randomised comparisons
# --------------------------------------------------------------------------------------------


def spec_inc(xmin, xmax, ymin, ymax, x):
    x = np.asarray(x, dtype=float)
    t = np.clip((x - xmin) / (xmax - xmin), 0.0, 1.0)
    return (ymax - ymin) * (0.5 * np.cos(np.pi * t + np.pi) + 0.5) + ymin


def spec_dec(xmin, xmax, ymin, ymax, x):
    x = np.asarray(x, dtype=float)
    t = np.clip((x - xmin) / (xmax - xmin), 0.0, 1.0)
    return (ymax - ymin) * (0.5 * np.cos(np.pi * t) + 0.5) + ymin


def spec_reg_pinv(M, lam, thr):
    U, s, Vt = np.linalg.svd(np.atleast_2d(M), full_matrices=False)
    p = spec_dec(0.0, thr, 0.0, lam, s)
    return (Vt.T * (s / (s**2 + p))) @ U.T


def spec_icat_pinv(X, A, Q, lam, thr, eta):
    X = np.atleast_2d(X)
    m, n = X.shape
    A = np.diag(A) if np.ndim(A) == 1 else np.asarray(A, float)
    IQ = np.eye(n) - Q
    M = X.T @ A @ A @ X + X.T @ (np.eye(m) - A) @ A @ X + eta * IQ.T @ IQ
    return spec_reg_pinv(M, lam, thr) @ X.T @ A @ A


def spec_icat_task(A, J, Q, rho, xdot, lam=1e-4, thr=1e-2, eta=10.0):
    J = np.atleast_2d(J)
    n = J.shape[1]
    X = J @ Q
    P1 = spec_icat_pinv(X, A, Q, lam, thr, eta)
    P2 = spec_icat_pinv(X, A, np.eye(n), lam, thr, eta)
    Qn = Q @ (np.eye(n) - P2 @ X)
    W = X @ P1
    T = Q @ P2 @ W
    rho_n = (np.eye(n) - T @ J) @ rho + T @ np.asarray(xdot, float).reshape(-1)
    return Qn, rho_n
