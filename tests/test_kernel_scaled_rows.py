"""The compiled kernel on rows weighted 1e-6 next to 1e5 (fuzz ``scaled``, docs/numerics.md §2
step 7 and §4): it meets the independent reference on every level, as the numpy cascade does.

Each case failed on the kernel before its fix, with the numpy backends exact:

* 77000425 — the lock test was absolute (``|w| > active_tol``): a row of norm 6e-6 left
  violated by 1.7e-7 was pinned, level 9 came out 3.19 instead of 1.88. Now the numpy path's
  test of unit rows, ``|w| > active_tol · ‖J_i‖ · ‖ẏ‖``.
* 5000109 — the proximal weight ε = 1e-12 weighed as much as a row of norm 1.2e-6 (its part of
  each working-set solve halved), and a held row whose residual had the wrong sign by 1e-14
  hid a better point from the normwise certificate: level 0 ‖w‖² 4e-11 instead of 2e-26 (under
  the 1e-10 criterion), level 1 off by 1e21.
* 5000039 — a lock held by the pull of a row of norm 1e-5, its multiplier's wrong sign hidden
  in the normwise test: level 1 7e-13 instead of 4e-34, level 2 2.4× too low.
"""

from __future__ import annotations

import warnings

import fuzz_cases as F
import lexref
import pytest

import hqp


@pytest.mark.parametrize("seed", [77000425, 5000109, 5000039])
def test_kernel_meets_the_reference_on_every_level_of_scaled_rows(seed):
    levels = F.case("scaled", seed)
    ref = lexref.solve(F.to_bounds(levels, F.n_vars(levels)))
    assert ref.certified
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hqp.CascadeQP("quadprog", kernel="numba").solve(F.to_hqp(levels))
    k = F.first_wrong_level(sol.residuals, ref.residuals)
    assert k is None, (k, sol.residuals[k], ref.residuals[k], sol.fallbacks)
