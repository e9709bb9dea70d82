"""Seeded randomized agreement over the parameter space: exact spectrum vs the
independent collocation oracle (1e-8), modal N = 32 and FEM 64 (1e-6 on every resolved
value; no resolved value spurious), and the same stability verdict from all."""

import numpy as np
import pytest

from .agreement import compare, random_case

SEED = 20261214
N_CASES = 24


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(SEED)
    return [random_case(rng) for _ in range(N_CASES)]


@pytest.mark.parametrize("i", range(N_CASES))
def test_random_case(cases, i):
    p, g = cases[i]
    r = compare(p, g, fem=(i % 3 == 0))
    assert r.n_compared >= 4
    assert r.collocation < 1e-8, (p, g, r)
    assert r.modal < 1e-6, (p, g, r)
    assert r.modal_missed < 1e-6, (p, g, r)
    assert r.fem < 1e-6, (p, g, r)
    assert len(set(r.verdicts.values())) == 1, (p, g, r.verdicts)
