import numpy as np
import pytest
from scipy import sparse
from scipy.sparse import csgraph

from solvers.misocp.formulation import candidate_pairs
from solvers.misocp.plugins import forest_reductions
from solvers.tree_search import ForestOracle
from usnet_opt.links import DEFAULT_LINK_MODEL

from tests.solvers.conftest import benchmark_instance

pytestmark = pytest.mark.solver


def _forest(pairs, rng, size):
    """Indices of up to ``size`` pairs that form a forest: part of a random spanning forest (SciPy)."""
    ends = np.asarray(pairs)
    n = int(ends.max()) + 1
    weights = sparse.coo_matrix((1.0 + rng.random(len(pairs)), (ends[:, 0], ends[:, 1])), shape=(n, n))
    tree = csgraph.minimum_spanning_tree(weights.tocsr()).tocoo()
    index = {pair: k for k, pair in enumerate(pairs)}
    links = [index[(int(min(a, b)), int(max(a, b)))] for a, b in zip(tree.row, tree.col)]
    return [links[k] for k in rng.permutation(len(links))[:size]]


def test_the_memo_gives_the_answers_of_a_fresh_computation_on_every_node():
    positions = benchmark_instance(15, seed=3)
    oracle = ForestOracle(positions, float(DEFAULT_LINK_MODEL.range))
    pairs = [tuple(int(v) for v in pair) for pair in candidate_pairs(positions, link_range=120.0, upper_bound=150.0)[0]]
    rng = np.random.default_rng(0)
    memo: dict = {}
    answers = set()
    for _ in range(60):
        lower, upper = np.zeros(len(pairs)), np.ones(len(pairs))
        lower[_forest(pairs, rng, int(rng.integers(0, 8)))] = 1.0
        upper[rng.random(len(pairs)) < 0.2] = 0.0
        upper[lower > 0.5] = 1.0
        limit = float(rng.choice([60.0, 90.0, 120.0]))
        fresh = forest_reductions(pairs, lower.tolist(), upper.tolist(), oracle, limit)
        # Twice through the memo: the second call reads what the first one stored.
        for _ in range(2):
            assert forest_reductions(pairs, lower.tolist(), upper.tolist(), oracle, limit, memo) == fresh
        answers.add("cut off" if fresh is None else "fixed" if fresh else "nothing")
    # The nodes drawn exercise both kinds of reduction.
    assert {"cut off", "fixed"} <= answers
    assert 0 < len(memo) <= 60
