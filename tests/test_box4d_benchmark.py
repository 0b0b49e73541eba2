"""benchmarks/box4d.py: the breakdown of a 4-D box's mesh adds up."""

import numpy as np
import pytest

import ndmesh
from benchmarks.box4d import faces_on, layer


@pytest.fixture(scope="module")
def coarse():
    lo, hi = np.zeros(4), np.ones(4)
    return ndmesh.generate(ndmesh.Box(lo, hi), 0.5, seed=0), lo, hi


def test_classes_cover_the_cells(coarse):
    mesh, lo, hi = coarse
    r = layer(mesh, lo, hi)
    shares = np.array([share for share, _ in r["classes"].values()])
    means = np.array([mq for _, mq in r["classes"].values()])
    assert shares.sum() == pytest.approx(1.0)
    assert (shares * means).sum() == pytest.approx(r["q"])
    assert 0 < r["min_dihedral"] <= 180


def test_every_edge_segment_is_counted_once(coarse):
    mesh, lo, hi = coarse
    side = faces_on(mesh.points, lo, hi)
    on_edges = int(((side != 0).sum(axis=1) == 3).sum())  # the samples inside the 32 edges
    r = layer(mesh, lo, hi)
    assert sum(n for n, _ in r["segments"].values()) == on_edges + 32
    assert min(r["segments"]) >= 1
    # a triangle on a 2-face of a 4-D box lies in one cell or more, and there are some
    assert min(r["triangles"]) >= 1 and sum(n for n, _ in r["triangles"].values()) > 0
