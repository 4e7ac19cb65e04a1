"""Depth codes from the occlusion graph (Sec. 3.2): known graphs, cycle breaking, a picture."""

from __future__ import annotations

import random

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mcflow.depth import break_cycles, depth_codes, depth_order, draw_graph, occlusion_graph


def test_graph_has_every_feature_and_weights():
    g = occlusion_graph({("box", "ball"): 11, ("ball", "box"): 0, ("ball", "ball"): 3}, ["ball", "box", "net"])
    assert set(g.nodes) == {"ball", "box", "net"}
    assert list(g.edges(data="weight")) == [("box", "ball", 11)]  # zero counts and self-pairs dropped
    with pytest.raises(ValueError, match=r"names feature 'bat', which is not among the tracked features"):
        occlusion_graph({("bat", "ball"): 2}, ["ball"])


def test_chain():
    codes, g, removed = depth_order({("a", "b"): 5, ("b", "c"): 2}, ["c", "b", "a"])
    assert codes == {"a": 0, "b": 1, "c": 2} and removed == [] and g.number_of_edges() == 2


def test_cycle_loses_its_least_weight_edge():
    ev = {("a", "b"): 9, ("b", "c"): 7, ("c", "a"): 2, ("c", "d"): 4}
    codes, g, removed = depth_order(ev, ["a", "b", "c", "d"])
    assert removed == [("c", "a", 2)]
    assert not g.has_edge("c", "a") and g.edges["a", "b"]["weight"] == 9
    assert codes == {"a": 0, "b": 1, "c": 2, "d": 3}


def test_two_cycles_sharing_an_edge():
    # a<->b (b->a weak) and b->c->a: the lightest edge of the component goes first, then the next.
    ev = {("a", "b"): 10, ("b", "a"): 1, ("b", "c"): 6, ("c", "a"): 3}
    g, removed = break_cycles(occlusion_graph(ev, "abc"))
    assert removed == [("b", "a", 1), ("c", "a", 3)]
    assert nx.is_directed_acyclic_graph(g)
    assert depth_codes(g) == {"a": 0, "b": 1, "c": 2}


def test_only_cycle_edges_are_candidates():
    # The weight-1 edge d->a lies on no cycle: it must stay; the cycle's weight-5 edge goes.
    ev = {("d", "a"): 1, ("a", "b"): 8, ("b", "a"): 5}
    codes, g, removed = depth_order(ev, "abd")
    assert removed == [("b", "a", 5)] and g.has_edge("d", "a")
    assert codes == {"d": 0, "a": 1, "b": 2}


def test_forest_groups_are_independent():
    ev = {("box", "ball"): 4, ("tree", "dog"): 3, ("dog", "cat"): 1}
    codes, g, _ = depth_order(ev, ["ball", "box", "cat", "dog", "tree"])
    assert codes == {"ball": 1, "box": 0, "cat": 2, "dog": 1, "tree": 0}
    assert nx.number_weakly_connected_components(g) == 2


def test_diamond_longest_path_wins():
    # a -> b -> d and a -> c -> e -> d: d is three hops deep, not two.
    ev = {("a", "b"): 1, ("b", "d"): 1, ("a", "c"): 1, ("c", "e"): 1, ("e", "d"): 1}
    assert depth_order(ev, "abcde")[0] == {"a": 0, "b": 1, "c": 1, "d": 3, "e": 2}
    # Two unoccluded nodes: the longest path from either counts.
    ev = {("a", "c"): 2, ("b", "x"): 2, ("x", "c"): 2}
    assert depth_order(ev, "abcx")[0] == {"a": 0, "b": 0, "x": 1, "c": 2}


def test_isolated_feature_is_unoccluded():
    codes, g, removed = depth_order({}, ["ball"])
    assert codes == {"ball": 0} and list(g.nodes) == ["ball"] and removed == []
    assert depth_order({("a", "b"): 1}, ["a", "b", "lonely"])[0]["lonely"] == 0


def test_ties_are_broken_by_names_whatever_the_insertion_order():
    ev = {("a", "b"): 3, ("b", "a"): 3}
    results = set()
    for order in (["a", "b"], ["b", "a"]):
        for items in (list(ev.items()), list(ev.items())[::-1]):
            codes, _, removed = depth_order(dict(items), order)
            results.add((tuple(sorted(codes.items())), tuple(removed)))
    # One answer for every order: (a, b) sorts first among equal weights and goes; b -> a is left.
    assert results == {((("a", 1), ("b", 0)), (("a", "b", 3),))}
    ring = {("p", "q"): 2, ("q", "r"): 2, ("r", "p"): 2}
    assert depth_order(ring, "rqp")[2] == [("p", "q", 2)]
    assert depth_order(ring, "rqp")[0] == {"q": 0, "r": 1, "p": 2}


def test_break_cycles_does_not_modify_its_input():
    g = occlusion_graph({("a", "b"): 2, ("b", "a"): 1}, "ab")
    h, removed = break_cycles(g)
    assert g.number_of_edges() == 2 and h.number_of_edges() == 1 and removed == [("b", "a", 1)]


def test_depth_codes_refuses_a_cycle():
    with pytest.raises(ValueError, match="has a cycle"):
        depth_codes(occlusion_graph({("a", "b"): 2, ("b", "a"): 1}, "ab"))


@st.composite
def weighted_digraphs(draw):
    n = draw(st.integers(1, 9))
    names = [f"f{k}" for k in range(n)]
    pairs = [(a, b) for a in names for b in names if a != b]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=min(len(pairs), 30))) if pairs else []
    weights = draw(st.lists(st.integers(1, 6), min_size=len(chosen), max_size=len(chosen)))
    return names, dict(zip(chosen, weights))


@settings(max_examples=150, deadline=None)
@given(weighted_digraphs(), st.randoms(use_true_random=False))
def test_property_acyclic_and_codes_respect_edges(graph, rnd):
    names, ev = graph
    codes, g, removed = depth_order(ev, names)
    assert nx.is_directed_acyclic_graph(g)
    assert set(codes) == set(names)
    assert all(isinstance(c, int) and c >= 0 for c in codes.values())
    for u, v in g.edges:
        assert codes[u] < codes[v]
    for n in names:
        assert (codes[n] == 0) == (g.in_degree(n) == 0)
    # Nothing is removed from an acyclic graph, and only evidence edges are removed.
    assert g.number_of_edges() + len(removed) == len(ev)
    assert all(ev[(u, v)] == w for u, v, w in removed)
    if nx.is_directed_acyclic_graph(occlusion_graph(ev, names)):
        assert removed == []
    # Deterministic: shuffled insertion gives the same answer.
    items, order = list(ev.items()), list(names)
    rnd.shuffle(items)
    rnd.shuffle(order)
    again = depth_order(dict(items), order)
    assert again[0] == codes and again[2] == removed


# ---------------------------------------------------------------------- picture
def test_draw_graph_like_fig3():
    ev = {("A", "B"): 12, ("B", "C"): 7, ("C", "A"): 1, ("D", "E"): 5}
    codes, g, removed = depth_order(ev, list("ABCDEG"))
    img = draw_graph(g, codes, removed)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.shape[0] > 200 and img.shape[1] > 300
    np.testing.assert_array_equal(img, draw_graph(g, codes, removed))  # deterministic
    ink = (img < 128).all(axis=2).mean()
    assert 0.005 < ink < 0.2
    # Rows by depth: three rows (codes 0..2) make a taller picture than one row.
    flat_codes, flat_g, _ = depth_order({}, list("ABCDEG"))
    flat = draw_graph(flat_g, flat_codes)
    assert img.shape[0] > flat.shape[0] + 150
    # The removed cycle edge shows as grey that the picture without it lacks.
    grey = (np.abs(img.astype(int) - 160).max(axis=2) <= 12).sum()
    plain = draw_graph(g, codes)
    assert grey > (np.abs(plain.astype(int) - 160).max(axis=2) <= 12).sum() + 100
    # Unoccluded nodes have the warm fill, occluded ones the cool fill.
    warm = (np.abs(img.astype(int) - np.array([255, 236, 180])).max(axis=2) <= 4).sum()
    assert warm > 3 * 800  # A, D, G: discs of radius >= 20 px


def test_draw_empty_and_single():
    img = draw_graph(nx.DiGraph(), {})
    assert img.shape[2] == 3 and img.dtype == np.uint8
    with pytest.raises(ValueError, match=r"no depth code for node\(s\) \['x'\]"):
        g = nx.DiGraph()
        g.add_node("x")
        draw_graph(g, {})


def test_random_graphs_draw(seed=3):
    rng = random.Random(seed)
    names = [f"feature{k}" for k in range(7)]
    ev = {(rng.choice(names), rng.choice(names)): rng.randint(1, 9) for _ in range(12)}
    codes, g, removed = depth_order({k: v for k, v in ev.items() if k[0] != k[1]}, names)
    img = draw_graph(g, codes, removed)
    assert img.shape[0] >= 2 * 24 + (max(codes.values()) + 1) * 100
