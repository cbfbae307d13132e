"""The one plateau tie-break (airdrop.onboard.plateau) against a plain-Python count of the ties,
and the callers' former inline formulas, which it replaced (results must not move)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from airdrop.onboard.plateau import PLATEAU_TOLERANCE, middle_of, plateau_mask, plateau_middle

# few distinct levels so that plateaus (exact ties, and ties within the tolerance) are common
LEVEL = st.sampled_from([0.0, 0.25, 0.5, 0.5 * (1 - 1e-13), 0.5 * (1 - 1e-6), -1.0])
ROWS = st.lists(st.lists(LEVEL, min_size=1, max_size=9), min_size=1, max_size=5).filter(
    lambda r: len({len(x) for x in r}) == 1)


def _middle_by_hand(row, tol, upper):
    best = max(row)
    ties = [i for i, v in enumerate(row) if v >= best * (1 - tol)]
    if not ties:
        return 0
    return ties[len(ties) // 2] if upper else ties[(len(ties) - 1) // 2]


@settings(max_examples=200, deadline=None, derandomize=True)
@given(ROWS, st.booleans(), st.sampled_from([PLATEAU_TOLERANCE, 1e-9]))
def test_middle_equals_a_count_by_hand(rows, upper, tol):
    got = plateau_middle(np.array(rows), tol, upper=upper)
    assert list(got) == [_middle_by_hand(r, tol, upper) for r in rows]
    for r, g in zip(rows, got):
        assert plateau_middle(np.array(r), tol, upper=upper) == g        # 1-D gives the same


@settings(max_examples=200, deadline=None, derandomize=True)
@given(ROWS)
def test_equals_the_former_inline_copies(rows):
    s = np.array(rows)
    # onboard engine (batch): lower middle of score >= best (1 - 1e-12)
    tie = s >= s.max(axis=1)[:, None] * (1.0 - 1e-12)
    cum = np.cumsum(tie, axis=1)
    old = np.argmax(cum >= ((cum[:, -1] + 1) // 2)[:, None], axis=1)
    np.testing.assert_array_equal(plateau_middle(s), old)
    np.testing.assert_array_equal(plateau_mask(s), tie)
    # learning policy: upper middle of sv >= best (1 - 1e-9), rows with a positive best
    for row in s[s.max(axis=1) > 0]:
        tied = np.flatnonzero(row >= row.max() * (1 - 1e-9))
        assert plateau_middle(row, 1e-9, upper=True) == tied[tied.size // 2]
    # CARP: the whole array's ties
    np.testing.assert_array_equal(plateau_mask(s, axis=None), s >= s.max() * (1.0 - 1e-12))


def test_not_a_candidate_never_ties():
    """NaN and -inf are no candidates (the reference policy marks failed scores -inf)."""
    s = np.array([[-np.inf, -np.inf, -np.inf], [np.nan, 0.3, 0.3], [0.2, -np.inf, 0.2]])
    np.testing.assert_array_equal(plateau_mask(s), [[False] * 3, [False] * 3,
                                                    [True, False, True]])
    np.testing.assert_array_equal(plateau_middle(s), [0, 0, 0])
    assert middle_of(np.array([False, True, True, True, True])) == 2
    assert middle_of(np.array([False, True, True, True, True]), upper=True) == 3
