"""The graded starting lattice: the full lattice's kept points, at the cost of the kept ones."""

import numpy as np
import pytest

import ndmesh
from ndmesh.distmesh import graded, lattice
from ndmesh.errors import ConvergenceWarning, SizeError
from ndmesh.sizing import as_size_function, gradient_limited


class Counting(ndmesh.Box):
    """A box that counts the points its distance is evaluated at."""

    evaluations = 0

    def distance(self, p):
        self.evaluations += len(p)
        return super().distance(p)


def cone(centre, tip, slope, cap):
    return lambda p: np.minimum(tip + slope * np.linalg.norm(p - centre, axis=1), cap)


def _setup(domain, h):
    size, h0, _ = as_size_function(h, domain, geps=1e-3)
    return size, h0, 1e-3 * h0


def _full_lattice_kept(domain, size, h0, geps):
    """The full lattice's points inside (within geps times the local size over h0): those
    always kept, those kept at random."""
    p, lev = lattice.lattice(domain.bbox, h0, rng=np.random.default_rng(0), max_points=1e8, with_levels=True)
    hp = size(p)
    inside = domain(p) < geps * hp / h0
    p, lev, hp = p[inside], lev[inside], hp[inside]
    f = np.floor(np.log2(np.maximum(hp / h0, 1.0)))
    return p[lev > f], p[lev == f]


def _rows(a):
    return set(map(tuple, np.round(a, 9)))


CASES = {
    "square-minus-disk": (ndmesh.Box([-1, -1], [1, 1]) - ndmesh.Ball([0.3, 0], 0.4), cone([-0.5, 0.5], 0.02, 0.3, 0.3)),
    "implicit-ellipse": (  # f / |∇f| is not a distance
        ndmesh.Implicit(lambda p: (p[:, 0] / 1.5) ** 2 + (p[:, 1] / 0.5) ** 2 - 1, [[-1.5, -0.5], [1.5, 0.5]]),
        cone([1.5, 0], 0.01, 0.3, 0.2),
    ),
    "ball-3d": (ndmesh.Ball([0, 0, 0], 1.0), cone([0, 0, 1], 0.04, 0.3, 0.3)),
    "ball-3d-grid": (ndmesh.Ball([0, 0, 0], 1.0), gradient_limited([[0, 0, 1]], [0.03], [[-1] * 3, [1] * 3], h_max=0.3)),
    "box-4d": (ndmesh.Box([0] * 4, [1] * 4), cone([0.5] * 4, 0.08, 0.3, 0.4)),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_kept_points_are_the_full_lattices(name, monkeypatch):
    # Without jitter the graded lattice's points are the full lattice's, bit for bit:
    # it keeps all the points the thinning always keeps, and no point it never keeps.
    monkeypatch.setattr(lattice, "JITTER", 0.0)
    domain, h = CASES[name]
    size, h0, geps = _setup(domain, h)
    must, maybe = _full_lattice_kept(domain, size, h0, geps)
    p, dist = graded.graded_points(domain, size, h0, geps, np.random.default_rng(0), 1e8)
    kept = _rows(p)
    assert _rows(must) <= kept <= _rows(must) | _rows(maybe)
    assert len(must) < len(p) < len(must) + len(maybe)
    np.testing.assert_array_equal(dist, domain(p))


def test_density_follows_the_size():
    # The size is smallest (h0) on a plateau around the centre, and the
    # kept points number ∫ h^-3 (one lattice point per h0^3, thinned by (h0/h)^3).
    domain = ndmesh.Box([0, 0, 0], [2, 2, 2])

    def h(p):
        return np.clip(0.05 + 0.3 * (np.linalg.norm(p - 1.0, axis=1) - 0.2), 0.05, 0.3)

    size, h0, geps = _setup(domain, h)
    assert h0 == pytest.approx(0.05)
    n = 100
    x = (np.arange(n) + 0.5) * 2 / n
    grid = np.stack(np.meshgrid(x, x, x, indexing="ij"), -1).reshape(-1, 3)
    expected = np.sum(h(grid) ** -3.0) * (2 / n) ** 3
    counts = [len(graded.graded_points(domain, size, h0, geps, np.random.default_rng(s), 1e7)[0])
              for s in range(3)]
    assert np.mean(counts) == pytest.approx(expected, rel=0.03)


def test_same_seed_same_points():
    domain, h = CASES["ball-3d"]
    size, h0, geps = _setup(domain, h)
    a, b, c = (graded.graded_points(domain, size, h0, geps, np.random.default_rng(s), 1e7)[0] for s in (5, 5, 6))
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_fine_near_one_point_of_a_large_box_is_built_at_the_cost_of_its_points():
    # The full lattice at h0 = 0.02 in a 20^3 box has 1e9 points; the size keeps about 1e4.
    domain = Counting([0, 0, 0], [20, 20, 20])
    size, h0, geps = _setup(domain, cone([10, 10, 10], 0.02, 0.3, 1.0))
    assert h0 == pytest.approx(0.02, rel=1e-3)
    assert lattice.checked_size(domain.bbox, 1.0, 5e6)[0] < 30  # the box itself is small
    lattice.checked_size(domain.bbox, h0, 5e6, size=size)  # not refused
    domain.evaluations = 0
    p = lattice.initial_points(domain, size, h0, False, np.empty((0, 3)), geps, np.random.default_rng(0), 5e6)
    assert 5e3 < len(p) < 2e4
    assert domain.evaluations < 8 * len(p)


def test_a_size_too_fine_everywhere_is_refused_before_the_lattice():
    domain = Counting([0, 0, 0], [1, 1, 1])
    h = lambda p: np.full(len(p), 1e-3)  # noqa: E731
    with pytest.raises(SizeError, match="max_points"):
        ndmesh.generate(domain, h, max_points=10**6)
    assert domain.evaluations < 1e5  # the probes and the search for the smallest size only


def test_the_build_stops_before_a_level_exceeds_max_points():
    # A point source the box's samples miss: the estimate passes, the build refuses.
    domain = Counting([0, 0, 0], [20, 20, 20])
    size, h0, geps = _setup(domain, cone([10.01, 10.01, 10.01], 0.002, 0.3, 1.0))
    lattice.checked_size(domain.bbox, h0, 1e5, size=size)
    domain.evaluations = 0
    with pytest.raises(SizeError, match="max_points"):
        graded.graded_points(domain, size, h0, geps, np.random.default_rng(0), 1e5)
    assert domain.evaluations < 1e5


def test_slope_of_a_gradient_limited_size_is_its_grading():
    size = gradient_limited([[0.5, 0.5, 0.5]], [0.05], [[0, 0, 0], [1, 1, 1]], h_max=0.2, grading=0.3)
    assert 0.2 < graded.slope(size) <= 0.3 + 1e-9
    assert graded.slope(lambda p: p[:, 0]) == graded.SIZE_SLOPE


def test_generate_meshes_a_fine_spot_in_a_large_box():
    # The full lattice at 0.02 in a 10^3 box (1.25e8 points) was refused by max_points.
    h = cone([5, 5, 5], 0.02, 0.3, 1.0)
    with pytest.warns(ConvergenceWarning):  # 5 iterations: only the start is under test
        mesh = ndmesh.generate(ndmesh.Box([0] * 3, [10] * 3), h, max_iter=5,
                               settings=ndmesh.Settings(3, stages=()), strict=False)
    e = mesh.edges()
    near = np.linalg.norm(mesh.points[e].mean(axis=1) - 5, axis=1) < 0.1
    assert near.sum() > 20
    assert (mesh.volumes() > 0).all()
