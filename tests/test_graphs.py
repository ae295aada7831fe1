import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from marl_consensus import TOPOLOGIES, make_graph

N = st.integers(2, 32)


@pytest.mark.parametrize("topology", ["complete", "ring", "path", "star"])
@given(n=N)
def test_algebraic_connectivity_matches_closed_form(topology, n):
    expected = {
        "complete": n,
        "ring": 2 * (1 - np.cos(2 * np.pi / n)) if n > 2 else 2.0,
        "path": 2 * (1 - np.cos(np.pi / n)),
        "star": 1.0 if n > 2 else 2.0,  # S_2 is a single edge
    }[topology]
    g = make_graph(topology, n)
    assert g.algebraic_connectivity() == pytest.approx(expected, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("topology", TOPOLOGIES)
@given(n=N, seed=st.integers(0, 2**16))
def test_laplacian_properties(topology, n, seed):
    g = make_graph(topology, n, seed=seed)
    lap = g.laplacian
    assert lap.shape == (n, n)
    np.testing.assert_array_equal(lap, lap.T)
    np.testing.assert_allclose(lap @ np.ones(n), 0.0, atol=1e-12)
    assert np.linalg.eigvalsh(lap)[0] > -1e-9
    assert g.algebraic_connectivity() > 1e-9  # connected
    assert g.max_degree == max(len(g.neighbors(i)) for i in range(n))
    for i in range(n):
        assert i not in g.neighbors(i)
        for j in g.neighbors(i):
            assert i in g.neighbors(j)


@pytest.mark.parametrize("model", ["geometric", "erdos_renyi"])
def test_random_graph_is_seeded(model):
    a = make_graph("random", 12, seed=3, model=model).adjacency
    b = make_graph("random", 12, seed=3, model=model).adjacency
    c = make_graph("random", 12, seed=4, model=model).adjacency
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_neighbor_table_pads_with_mask():
    g = make_graph("star", 5)
    index, mask = g.neighbor_table()
    assert index.shape == mask.shape == (5, 4)
    assert mask[0].all() and mask[1].sum() == 1
    assert index[1, 0] == 0 and (index[1, 1:] == 1).all()


def test_explicit_adjacency():
    a = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]])
    g = make_graph(a)
    assert g.neighbors(1) == (0, 2)
    np.testing.assert_array_equal(g.laplacian, make_graph("path", 3).laplacian)


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        (("hexagon", 4), {}, "unknown topology 'hexagon'; valid: complete, ring, path, star, random"),
        (("ring", 1), {}, "n >= 2"),
        (("ring", 2.5), {}, "n >= 2"),
        ((np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]]),), {}, "disconnected"),
        ((np.array([[0, 1], [0, 0]]),), {}, "symmetric"),
        ((np.array([[1, 1], [1, 0]]),), {}, "self-loops"),
        ((np.zeros((1, 1)),), {}, "n >= 2"),
        (("random", 10), {"model": "smallworld"}, "unknown random graph model 'smallworld'; valid"),
        (("random", 10), {"radius": 1e-6, "max_tries": 5}, "no connected random geometric graph"),
        (("random", 10), {"raduis": 0.5}, r"unknown arguments \['raduis'\]"),
        (("ring", 4), {"p": 0.5}, "takes no extra arguments"),
    ],
)
def test_bad_input_raises_clear_error(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_graph(*args, **kwargs)
