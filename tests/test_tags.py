"""Boundary patch tags for analytic CSG and for surfaces."""

import numpy as np
import pytest
from surface_shapes import cube

import ndmesh
from ndmesh.errors import NdmeshError
from ndmesh.tags import boundary_tags, patch_names


def facet_data(mesh):
    f = mesh.boundary_facets()
    p = mesh.points[f]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return f, p.mean(axis=1), n / np.linalg.norm(n, axis=1)[:, None]


@pytest.fixture(scope="module")
def box_mesh():
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    return box, ndmesh.generate(box, 0.3, slivers=False)


def test_box_faces_get_their_own_ids(box_mesh):
    box, mesh = box_mesh
    f, _, n = facet_data(mesh)
    tags = boundary_tags(mesh, box)
    assert tags.shape == (len(f),)
    assert set(tags.tolist()) == set(range(6))
    # Id 2k + s is the face normal to axis k on side s: the facet normals agree.
    axis, upper = tags // 2, tags % 2
    expected = np.zeros_like(n)
    expected[np.arange(len(n)), axis] = np.where(upper == 1, 1.0, -1.0)
    assert np.abs(n - expected).max() < 1e-6
    assert patch_names(box)[:2] == ["0: box x-", "1: box x+"]


def test_csg_leaves_are_numbered_in_order():
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    domain = box - ndmesh.Ball([1, 1, 1], 0.5)
    mesh = ndmesh.generate(domain, 0.2, slivers=False)
    _, c, _ = facet_data(mesh)
    tags = boundary_tags(mesh, domain)
    off_box = ((c > 0.02) & (c < 0.98)).all(axis=1)  # only the ball is there
    assert (tags[off_box] == 6).all() and off_box.sum() > 10
    assert (np.abs(np.linalg.norm(c[tags == 6] - 1, axis=1) - 0.5) < 0.05).all()
    assert set(tags[tags < 6].tolist()) == set(range(6))
    assert len(patch_names(domain)) == 7 and patch_names(domain)[6] == "6: ball"


def test_transformed_leaves_keep_their_faces():
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    moved = box.translated([2.0, 0.0, 0.0]).scaled(2.0)
    mesh = ndmesh.generate(moved, 0.6, slivers=False)
    tags = boundary_tags(mesh, moved)
    _, _, n = facet_data(mesh)
    assert set(tags.tolist()) == set(range(6))
    assert (n[tags == 1, 0] > 0.99).all()  # the upper x face


def test_cylinder_side_and_caps():
    cyl = ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0)
    mesh = ndmesh.generate(cyl, 0.2, slivers=False)
    tags = boundary_tags(mesh, cyl)
    _, c, _ = facet_data(mesh)
    assert set(tags.tolist()) == {0, 1, 2}
    assert (c[tags == 2, 2] > 0.49).all() and (c[tags == 1, 2] < -0.49).all()


def test_surface_patches_follow_feature_edges():
    surf = ndmesh.Surface(*cube(3))
    mesh = ndmesh.generate(surf, 0.25, slivers=False)
    tags = boundary_tags(mesh, surf)
    _, _, n = facet_data(mesh)
    assert set(tags.tolist()) == set(range(6))
    for t in range(6):  # one patch, one normal
        assert np.abs(n[tags == t] - n[tags == t][0]).max() < 1e-6
    assert patch_names(surf)[0] == "0: surface patch 0"


def test_bad_domain_is_refused(box_mesh):
    _, mesh = box_mesh
    with pytest.raises(NdmeshError, match="Geometry"):
        boundary_tags(mesh, lambda p: p[:, 0])
    with pytest.raises(NdmeshError, match="2-D domain"):
        boundary_tags(mesh, ndmesh.Ball([0, 0], 1.0))


# -- tags in files ----------------------------------------------------------------------
def test_tags_are_written_to_vtu_and_msh(tmp_path, box_mesh):
    import meshio

    box, mesh = box_mesh
    tags = boundary_tags(mesh, box)
    facets = mesh.boundary_facets()
    for suffix in (".vtu", ".vtk"):
        path = tmp_path / f"box{suffix}"
        mesh.write(path, boundary_tags=tags)
        m = meshio.read(path)
        assert [b.type for b in m.cells] == ["tetra", "triangle"]
        assert np.array_equal(m.cells[1].data, facets)
        ids = m.cell_data["boundary_id"]
        assert (ids[0] == -1).all() and np.array_equal(ids[1], tags)
        assert np.isnan(m.cell_data["radius_ratio"][1]).all()
        back, data = ndmesh.read(path, with_cell_data=True)  # reads the cells only
        assert len(back.cells) == len(mesh.cells) and "boundary_id" not in data
    path = tmp_path / "box.msh"
    mesh.write(path, boundary_tags=tags)
    m = meshio.read(path)
    phys = m.cell_data["gmsh:physical"]
    volume, boundary = set(phys[0].tolist()), set(np.concatenate(phys[1:]).tolist())
    assert len(volume) == 1 and not volume & boundary  # no group shares the volume's tag
    assert boundary == set((tags + 1).tolist())
    assert m.field_data["domain"].tolist() == [volume.pop(), 3]
    assert m.field_data["boundary_5"].tolist() == [6, 2]
    back = ndmesh.read(path)
    assert {k: v.tolist() for k, v in back.boundary_groups.items()} == {
        f"boundary_{k}": np.flatnonzero(tags == k).tolist() for k in range(6)
    }


def test_bad_tags_are_refused(tmp_path, box_mesh):
    box, mesh = box_mesh
    tags = boundary_tags(mesh, box)
    with pytest.raises(NdmeshError, match="cannot hold boundary tags"):
        mesh.write(tmp_path / "box.npz", boundary_tags=tags)
    with pytest.raises(NdmeshError, match="one per boundary facet"):
        mesh.write(tmp_path / "box.vtu", boundary_tags=tags[1:])
    assert not (tmp_path / "box.vtu").exists()
