"""The validity gate: good meshes pass, each kind of broken mesh is caught and located."""

import json
import pickle

import numpy as np
import pytest

import ndmesh
from ndmesh import checks, simplices
from ndmesh.checks import validity
from ndmesh.errors import InvalidMeshError, InvalidMeshWarning, NdmeshError

CASES = {
    2: (ndmesh.Ball([0, 0], 1.0), 0.2),
    3: (ndmesh.Box([0, 0, 0], [1, 1, 1]) - ndmesh.Ball([1, 1, 1], 0.5), 0.25),
    4: (ndmesh.Ball([0, 0, 0, 0], 1.0), 0.5),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def generated(request):
    domain, h = CASES[request.param]
    mesh = ndmesh.generate(domain, h, seed=0)
    return domain, h, np.array(mesh.points), np.array(mesh.cells)


@pytest.fixture(scope="module")
def disk():
    domain, h = CASES[2]
    mesh = ndmesh.generate(domain, h, seed=0)
    return domain, h, np.array(mesh.points), np.array(mesh.cells)


def boundary_vertex(points, cells):
    """A boundary vertex and its outward unit normal (the disk's radius)."""
    k = int(np.unique(simplices.boundary_facets(cells))[0])
    return k, points[k] / np.linalg.norm(points[k])


def test_generated_meshes_pass_in_every_dimension(generated):
    domain, h, p, c = generated
    result = validity(p, c, domain, h=h)
    assert result.valid and result.failures() == []
    assert [x.name for x in result.ran()] == ["oriented", "closed", "inside", "on_surface"]
    assert all(x.count == 0 for x in result.ran())
    assert result.oriented.total == len(c) and result.inside.total == len(p)


def test_without_a_domain_only_the_mesh_checks_run(generated):
    _, _, p, c = generated
    result = validity(p, c)
    assert result.valid and result.inside is None and result.on_surface is None
    assert set(result.as_dict()) == {"valid", "oriented", "closed"}


def test_validity_does_not_change_its_input(generated):
    domain, h, p, c = generated
    p0, c0 = p.copy(), c.copy()
    validity(p, c, domain, h=h)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(c, c0)


def test_the_flat_test_is_scale_free(generated):
    """Good cells pass at any scale; a relative threshold cannot be fooled by units."""
    _, _, p, c = generated
    for scale in (1e-9, 1e9):
        assert validity(p * scale, c).oriented.ok


def test_an_inverted_cell_is_caught_and_located(disk):
    _, _, p, c = disk
    bad = c.copy()
    bad[7, [0, 1]] = bad[7, [1, 0]]
    result = validity(p, bad)
    assert not result.valid and result.oriented.offenders.tolist() == [7]
    assert result.closed.ok  # orientation does not change which facets pair up
    (line,) = result.failures()
    centroid = p[c[7]].mean(axis=0)
    assert line.startswith("oriented:") and "1 inverted" in line
    assert f"({centroid[0]:.4g}, {centroid[1]:.4g})" in line


def test_an_inverted_file_says_so():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    result = validity(p, [[1, 0, 2, 3]])
    assert result.oriented.count == 1 and "all are inverted" in result.failures()[0]


@pytest.mark.parametrize("d", [2, 3, 4])
def test_a_zero_volume_cell_is_caught(d):
    p = np.vstack([np.zeros(d), np.eye(d)])
    p[-1] = 0.5 * (p[0] + p[1])  # the last vertex on the first edge: flat
    result = validity(p, [list(range(d + 1))])
    assert result.oriented.offenders.tolist() == [0]
    assert "0 inverted, 1 flat" in result.failures()[0]


def test_a_nearly_flat_cell_is_caught_but_a_thin_one_is_not():
    p = np.array([[0, 0], [1, 0], [0.5, 1e-13]])
    assert not validity(p, [[0, 1, 2]]).oriented.ok
    p[2, 1] = 1e-3  # a sliver, but a valid cell: quality, not validity
    assert validity(p, [[0, 1, 2]]).oriented.ok


def test_nan_coordinates_fail_orientation():
    p = np.array([[0, 0], [1, 0], [np.nan, 1]])
    assert validity(p, [[0, 1, 2]]).oriented.count == 1


def test_two_tetrahedra_sharing_only_an_edge_are_a_pinch():
    p = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]])
    cells = simplices.oriented(p, [[0, 1, 2, 3], [0, 1, 4, 5]])
    result = validity(p, cells)
    assert result.oriented.ok and not result.closed.ok
    assert result.closed.offenders.tolist() == [[0, 1]]
    (line,) = result.failures()
    assert line.startswith("closed:") and "1 boundary edge not" in line and "(the first in 4;" in line
    assert "(0, 0, 0.5)" in line  # the middle of the shared edge


def test_two_triangles_sharing_only_a_vertex_are_a_pinch():
    p = np.array([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1.0]])
    result = validity(p, simplices.oriented(p, [[0, 1, 2], [0, 3, 4]]))
    assert result.closed.offenders.tolist() == [[0]] and "vertex" in result.failures()[0]


def test_a_vertex_outside_the_domain_is_caught(disk):
    domain, h, p, c = disk
    k = int(np.argmin(np.linalg.norm(p, axis=1)))  # an interior vertex, near the centre
    hole = domain - ndmesh.Ball(p[k], 0.05 * h)
    result = validity(p, c, hole, h=h)
    assert result.inside.offenders.tolist() == [k]
    assert result.on_surface.ok and result.oriented.ok and result.closed.ok
    (line,) = result.failures()
    assert line.startswith("inside:") and f"{p[k][0]:.4g}" in line
    assert result.inside.worst == pytest.approx(0.05, rel=1e-6)


@pytest.mark.parametrize(("shift", "outside"), [(-0.01, False), (0.01, True)])
def test_a_boundary_vertex_off_the_surface_is_caught(disk, shift, outside):
    domain, h, p, c = disk
    k, normal = boundary_vertex(p, c)
    q = p.copy()
    q[k] += shift * h * normal  # 10 times the tolerance, too little to invert a cell
    result = validity(q, c, domain, h=h)
    assert result.oriented.ok
    assert result.on_surface.offenders.tolist() == [k]
    assert result.inside.offenders.tolist() == ([k] if outside else [])
    line = next(x for x in result.failures() if x.startswith("on_surface:"))
    assert "1 of" in line and f"({q[k][0]:.4g}, {q[k][1]:.4g})" in line


def test_tolerances_follow_the_local_size(disk):
    domain, h, p, c = disk
    k, normal = boundary_vertex(p, c)
    q = p.copy()
    q[k] -= 0.01 * h * normal
    assert not validity(q, c, domain, h=h).on_surface.ok
    assert validity(q, c, domain, h=lambda x: np.full(len(x), 100 * h)).on_surface.ok
    assert not validity(q, c, domain).on_surface.ok  # h from the edges: about h


def test_as_dict_is_plain_json(disk):
    domain, h, p, c = disk
    bad = c.copy()
    bad[0, [0, 1]] = bad[0, [1, 0]]
    for result in (validity(p, c, domain, h=h), validity(p, bad, domain, h=h),
                   validity(*pinched_pair())):  # fmt: skip
        data = result.as_dict()
        assert json.loads(json.dumps(data)) == data
        assert data["valid"] is result.valid
        for check in result.ran():
            assert data[check.name]["ok"] is check.ok
            assert data[check.name]["count"] == check.count
    assert validity(p, bad).as_dict()["oriented"] == {"ok": False, "count": 1, "first": [0]}


def pinched_pair():
    p = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]])
    return p, simplices.oriented(p, [[0, 1, 2, 3], [0, 1, 4, 5]])


def test_checks_is_frozen(disk):
    _, _, p, c = disk
    result = validity(p, c)
    with pytest.raises(AttributeError):
        result.oriented = None
    with pytest.raises(ValueError):
        result.oriented.offenders[:] = 0


def test_the_gate_raises_an_ndmesh_error_carrying_the_checks():
    p, c = pinched_pair()
    assert issubclass(InvalidMeshError, NdmeshError)
    with pytest.raises(InvalidMeshError) as info:
        checks.gate(p, c)
    err = info.value
    assert isinstance(err, NdmeshError) and not err.checks.valid
    message = str(err)
    assert "closed:" in message and "strict=False" in message and "finer h" in message
    assert pickle.loads(pickle.dumps(err)).checks.closed.count == 1


def test_the_gate_warns_when_not_strict_and_is_silent_on_good_meshes(disk):
    domain, h, p, c = disk
    with pytest.warns(InvalidMeshWarning, match="closed:") as record:
        result = checks.gate(*pinched_pair(), strict=False)
    assert not result.valid and record[0].message.checks is not None
    assert checks.gate(p, c, domain, h=h).valid  # -W error: any warning would fail


def test_the_error_and_warning_also_take_a_plain_message():
    import warnings

    err = InvalidMeshError("pinched")
    assert err.checks is None and str(pickle.loads(pickle.dumps(err))) == "pinched"
    with pytest.warns(InvalidMeshWarning, match="flagged") as record:
        warnings.warn("flagged", InvalidMeshWarning)
    assert record[0].message.checks is None


def test_bad_shapes_are_an_ndmesh_error():
    with pytest.raises(NdmeshError, match="cells"):
        validity(np.zeros((3, 2)), [[0, 1]])
