"""CSG operands whose faces nearly coincide: a cylinder sunk a fraction of h into a box."""

import numpy as np
import pytest

import ndmesh


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_a_cylinder_sunk_into_a_box_meshes_valid(seed):
    """The union's distance near the cylinder's bottom face (inside the box) is only the
    depth in one operand: a vertex exposed across the concave rim was projected back and
    forth between the two operands' faces and stayed 0.27·h inside, off the surface. It is
    now retriangulated with surface points added instead."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(1.0, 1.6, 3)
    h = 0.14
    sunk = rng.uniform(0.05, 0.3) * h
    r, height = rng.uniform(0.3, 0.45), rng.uniform(0.5, 0.9)
    c = rng.uniform(r, a[:2] - r)
    union = ndmesh.Box([0, 0, 0], a) | ndmesh.Cylinder([*c, a[2] - sunk + height / 2], [0, 0, 1], r, height)
    mesh = ndmesh.generate(union, h, seed=seed)
    assert mesh.info["valid"]
    exact = a.prod() + np.pi * r * r * (height - sunk)
    assert abs(mesh.volumes().sum() / exact - 1) < 0.02  # the rim is sampled, the wall is chords
    assert ndmesh.quality.min_max_dihedral(mesh)[0].min() >= 20.0


def _notch(seed):
    """A box with a notch cut by a second box whose face lies in the box's face plane y = 0,
    and the 14 corners of the result."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(1.0, 1.6, 3)
    lo = np.array([rng.uniform(0.3, 0.7) * a[0], 0.0, rng.uniform(0.2, 0.5) * a[2]])
    hi = np.array([a[0] + rng.uniform(0.3, 0.8), rng.uniform(0.4, 0.8) * a[1], a[2] + 1.0])
    box = np.array([[x, y, z] for x in (0, a[0]) for y in (0, a[1]) for z in (0, a[2])])
    box = box[~(np.isclose(box[:, 0], a[0]) & (box[:, 1] == 0) & np.isclose(box[:, 2], a[2]))]
    notch = [[x, y, z] for x in (lo[0], a[0]) for y in (0, hi[1]) for z in (lo[2], a[2])]
    notch = np.array([p for p in notch if not (p[0] == a[0] and p[1] == 0 and p[2] == a[2])])
    return ndmesh.Box([0, 0, 0], a) - ndmesh.Box(lo, hi), np.vstack([box, notch])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_notch_in_a_face_plane_has_only_its_own_features(seed):
    """Where the notch's face lies in the box's face plane the distance is zero on a sheet
    (the face's part inside the notch) with the solid on neither side: the box's edges and
    corner on it are no features of the result (they were fixed points the mesh dropped),
    and the true corners where the box's edge enters the notch are found (to 1e-6·h)."""
    geom, corners = _notch(seed)
    h = 0.2
    features = geom.features(h)
    points = np.vstack([f.points for f in features if f.dim == 0])
    assert len(points) == len(corners)
    assert np.abs(points[:, None] - corners[None]).max(axis=2).min(axis=1).max() < 1e-6 * h
    mesh = ndmesh.generate(geom, h, seed=seed)
    assert mesh.info["valid"]
    assert mesh.info["features"]["lost"] == 0


@pytest.mark.parametrize("seed", range(4))
def test_a_slide_onto_a_face_inside_the_union_is_not_made(seed):
    """A boundary vertex sliding on a box's top face into the footprint of a cylinder sunk
    into it: the union's distance there is the depth in the cylinder, and Newton's steps
    stop on a face inside the union. Such a slide is refused; every slide made lands on
    the surface."""
    from ndmesh.constraints import SLIDE, Constraint

    rng = np.random.default_rng(seed)
    a, h = rng.uniform(1.0, 1.6, 3), 0.14
    r = rng.uniform(0.3, 0.45)
    c = rng.uniform(r + 0.1, a[:2] - r - 0.1)
    sunk = rng.uniform(0.02, 0.3) * h
    union = ndmesh.Box([0, 0, 0], a) | ndmesh.Cylinder([*c, a[2] - sunk + 0.35], [0, 0, 1], r, 0.7)
    angle = rng.uniform(0, 2 * np.pi, 200)
    p = np.column_stack([c + (r + rng.uniform(0.02, 0.1, 200))[:, None] * np.c_[np.cos(angle), np.sin(angle)],
                         np.full(200, a[2])])  # on the top face, outside the cylinder
    step = np.c_[rng.normal(size=(200, 2)) * 0.08, np.zeros(200)]
    n = len(p)
    record = Constraint(kind=np.full(n, SLIDE, dtype=np.int8), dim=np.full(n, 2), frame=np.zeros((n, 3, 3)),
                        framed=np.zeros(n, bool), boundary=np.ones(n, bool), smooth=np.ones(n, bool),
                        untilted=np.ones(n, bool), pinned=np.zeros(n, bool), parts=None)
    q = ndmesh.constraints.moved(p, np.arange(n), step, record, union)
    made = (q != p).any(axis=1)
    assert np.abs(union.distance(q)).max() <= 1e-3 * np.linalg.norm(step, axis=1).max()
    into = np.linalg.norm(p[:, :2] + step[:, :2] - c, axis=1) < r - 0.02  # aimed into the footprint
    assert (~made[into]).any() and made[~into].mean() > 0.9
