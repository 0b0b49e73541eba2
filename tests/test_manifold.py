"""The repair of pinched boundaries (ndmesh.distmesh.manifold) and the shapes it serves."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import ndmesh
from ndmesh.checks import SURFACE_TOL
from ndmesh.constraints import NOTCH
from ndmesh.distmesh.manifold import mended
from ndmesh.errors import ConvergenceWarning
from ndmesh.simplices import open_ridges

# Four tetrahedra around the edge a-b, a ring of four points about it.
RING = np.array([[0, 0, -1], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
CELLS = np.array([[0, 1, 2, 3], [0, 1, 3, 4], [0, 1, 4, 5], [0, 1, 5, 2]])
NONE = np.zeros(4, dtype=bool)


def test_two_sectors_around_an_edge_are_a_pinch():
    keep = np.array([True, False, True, False])
    assert len(open_ridges(CELLS[keep])) == 1


def test_the_gap_is_filled_when_cells_may_be_added():
    keep = np.array([True, False, True, False])
    out = mended(CELLS, keep, removable=NONE, addable=~keep)
    assert out.all() and len(open_ridges(CELLS[out])) == 0
    assert keep.tolist() == [True, False, True, False]  # the input is not changed


def test_a_bridging_cell_is_dropped_when_it_may_be_removed():
    keep = np.array([True, False, True, False])
    out = mended(CELLS, keep, removable=np.array([False, False, True, False]), addable=NONE)
    assert out.tolist() == [True, False, False, False]


def test_a_gap_across_a_fold_is_filled_with_cells_on_the_surface():
    """Cells whose vertices are all on the surface, their centroids outside (a scan's
    groove), fill the gap between two sectors when nothing else closes it."""
    keep = np.array([True, False, True, False])
    assert len(open_ridges(CELLS[mended(CELLS, keep, removable=NONE, addable=NONE)])) == 1
    out = mended(CELLS, keep, removable=NONE, addable=NONE, outside=~keep)
    assert len(open_ridges(CELLS[out])) == 0 and out[keep].all()


def test_nothing_changes_without_a_pinch_or_a_choice():
    closed = np.ones(4, dtype=bool)
    assert mended(CELLS, closed, removable=closed, addable=NONE).all()
    keep = np.array([True, False, True, False])
    assert mended(CELLS, keep, removable=NONE, addable=NONE).tolist() == keep.tolist()


def _family(name, seed):
    from benchmarks import families

    _, make = families.family(name)
    return make(np.random.default_rng(seed))


@pytest.mark.parametrize("seed", [0, 1])
def test_a_cone_meshes_with_a_closed_boundary(seed):
    """An implicit cone (apex and rim): the keep rule pinched the boundary where the
    surface bends within a cell (2-5 open ridges at seeds 0-3 before the repair)."""
    geom, h, facts = _family("cone", seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mesh = ndmesh.generate(geom, h, seed=seed)
    assert mesh.info["valid"] and len(open_ridges(mesh.cells)) == 0
    assert abs(mesh.volumes().sum() - facts["volume"]) < 0.02 * facts["volume"]


def test_boundary_vertices_reach_the_sharp_edge_of_an_implicit():
    """A capped hyperboloid as one Implicit (a max of three functions): six Newton steps
    left rim vertices 3e-3 h off the surface; the finish now iterates on those."""
    geom, h, _ = _family("implicit-quadric", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mesh = ndmesh.generate(geom, h)
    bv = np.unique(mesh.boundary_facets())
    assert np.abs(geom(mesh.points[bv])).max() <= SURFACE_TOL * h  # 3.3e-3 h before


def test_a_cell_on_the_boundary_may_be_dropped_alone():
    """Neither bulk change applies (nothing removable or addable); the local search
    drops the one cell whose vertices are all on the boundary."""
    keep = np.array([True, False, True, False])
    droppable = np.array([True, False, False, False])
    out = mended(CELLS, keep, removable=NONE, addable=NONE, droppable=droppable)
    assert out.tolist() == [False, False, True, False]


@pytest.mark.parametrize("name, seed, data", [("st-holes", 2, "pinch_st_holes_4d.npz"),
                                              ("csg4", 2, "pinch_csg4_4d.npz")])
def test_final_triangulation_of_thin_4d_parts_is_closed(name, seed, data):
    """The projected points of the final triangulation of two 4-D family members
    (regression data): a hole 0.5·h from a face, a random CSG. The keep rule pinched
    7 and 23 ridges; the bulk repair left 1 and 2, which failed the validity gate."""
    from ndmesh.distmesh import delaunay

    geom, _, _ = _family(name, seed)
    f = np.load(Path(__file__).parent / "data" / data)
    p, h = f["points"], float(f["h"])
    on = np.abs(geom(p)) <= 1e-3 * h
    t = delaunay.inside_simplices(p, geom.distance, 1e-3 * h, h=h, on_boundary=on,
                                  flat_geps=0.1 * h, gradient=geom.gradient)
    assert len(open_ridges(t)) == 0
    assert (geom(p[t].mean(axis=1)) < NOTCH * h).all()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_noisy_scan_meshes_with_a_closed_boundary(seed):
    """A tessellated sphere with 10 % radial noise at h = 0.4: the surface folds within a
    cell and four noise corners lie in one plane; the final triangulation pinched its
    boundary (2-5 open ridges at seeds 0-2), as on the rabbit, cow and bunny scans."""
    from surface_shapes import icosphere

    v, f = icosphere(3)
    rng = np.random.default_rng(seed)
    surface = ndmesh.Surface(v * (1 + 0.1 * rng.uniform(-1, 1, len(v)))[:, None], f)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        mesh = ndmesh.generate(surface, 0.4, seed=seed)
    assert mesh.info["valid"] and len(open_ridges(mesh.cells)) == 0
    assert abs(mesh.volumes().sum() / surface.volume - 1) < 0.1
