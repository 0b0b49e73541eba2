"""Named boundary groups: Geometry.named, Mesh.boundary_groups, and every format that keeps them."""

import logging

import meshio
import numpy as np
import pytest
from extras import needs

import ndmesh
from ndmesh.errors import GeometryError, NdmeshError
from ndmesh.mesh import Mesh
from ndmesh.tags import boundary_tags, group_names


def part(dim):
    """A box with a named inlet face, minus a ball named "hole"."""
    box = ndmesh.Box([0] * dim, [1] * dim).named({"x-": "inlet"})
    return box - ndmesh.Ball([0.5] * dim, 0.3).named("hole")


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def mesh(request):
    dim = request.param
    return ndmesh.generate(part(dim), 0.1 if dim == 2 else 0.25)


def facet_keys(points, facets):
    """Facets as sets of vertex coordinates: equal across renumberings."""
    return sorted(tuple(sorted(map(tuple, points[f].tolist()))) for f in facets)


def same_groups(a, b):
    """Equal names, in order, and equal facets (by coordinates) in each group."""
    fa, fb = a.boundary_facets(), b.boundary_facets()
    return list(a.boundary_groups) == list(b.boundary_groups) and all(
        facet_keys(a.points, fa[a.boundary_groups[k]])
        == facet_keys(b.points, fb[b.boundary_groups[k]])
        for k in a.boundary_groups
    )


# -- names on geometries ------------------------------------------------------------------
def test_default_names_and_renaming():
    box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    assert group_names(box) == ["x-", "x+", "y-", "y+", "z-", "z+"]
    assert group_names(box.named("walls")) == ["walls"] * 6
    assert group_names(box.named({"x-": "inlet", 1: "outlet"}))[:3] == ["inlet", "outlet", "y-"]
    assert group_names(box) == ["x-", "x+", "y-", "y+", "z-", "z+"]  # the input is unchanged
    cyl = ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.2, 2.0)
    assert group_names(box - cyl)[6:] == ["cylinder side", "cylinder bottom", "cylinder top"]
    assert group_names((box - cyl).named({"cylinder side": "bore"}))[6] == "bore"
    assert group_names(part(2)) == ["inlet", "x+", "y-", "y+", "hole"]
    assert ndmesh.tags.patch_names(ndmesh.Box([0, 0], [1, 1]))[0] == "0: box x-"


def test_names_survive_transforms():
    box = ndmesh.Box([0, 0], [1, 1])
    assert group_names(box.named("a").translated([1, 0]).scaled(2)) == ["a"] * 4
    assert group_names(box.translated([1, 0]).named("b").rotated([[0, -1], [1, 0]])) == ["b"] * 4
    assert (
        group_names(box.translated([1, 0]).named("b").translated([0, 1]).named({"b": "c"}))
        == ["c"] * 4
    )


@pytest.mark.parametrize(
    "names", [{"nope": "x"}, {7: "x"}, {"x-": ""}, {"x-": "a:b"}, 'say "hi"', 3]
)
def test_bad_names_are_refused(names):
    with pytest.raises(GeometryError):
        ndmesh.Box([0, 0], [1, 1]).named(names)


def test_naming_changes_no_distance_and_no_id(mesh):
    plain = ndmesh.Box([0] * mesh.dim, [1] * mesh.dim) - ndmesh.Ball([0.5] * mesh.dim, 0.3)
    named = part(mesh.dim)
    p = mesh.points
    assert np.array_equal(plain(p), named(p)) and np.array_equal(
        plain.gradient(p), named.gradient(p)
    )
    assert np.array_equal(plain.feature_points(0.1), named.feature_points(0.1))
    assert np.array_equal(plain.crease_samples(0.1), named.crease_samples(0.1))
    assert np.array_equal(boundary_tags(mesh, plain), boundary_tags(mesh, named))


@pytest.mark.parametrize("dim", [2, 3])
def test_a_named_geometry_meshes_bit_identically(dim):
    plain = ndmesh.Box([0] * dim, [1] * dim) - ndmesh.Ball([1] * dim, 0.5)
    named = ndmesh.Box([0] * dim, [1] * dim).named("outer") - ndmesh.Ball([1] * dim, 0.5).named(
        "cut"
    )
    a, b = (
        ndmesh.generate(plain, 0.15 if dim == 2 else 0.3),
        ndmesh.generate(named, 0.15 if dim == 2 else 0.3),
    )
    assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)
    assert list(b.boundary_groups) == ["outer", "cut"]
    outer = np.sort(np.concatenate([v for k, v in a.boundary_groups.items() if k != "ball"]))
    assert np.array_equal(b.boundary_groups["outer"], outer)
    assert np.array_equal(b.boundary_groups["cut"], a.boundary_groups["ball"])


# -- groups in memory -----------------------------------------------------------------------
def test_generated_groups_partition_the_boundary(mesh):
    groups = mesh.boundary_groups
    assert list(groups) == group_names(part(mesh.dim))
    every = np.sort(np.concatenate(list(groups.values())))
    assert np.array_equal(every, np.arange(len(mesh.boundary_facets())))  # each facet once
    corners = mesh.points[mesh.boundary_facets()]  # (b, d, d)
    assert (np.abs(corners[groups["inlet"]][..., 0]) < 1e-9).all()
    assert (np.abs(np.linalg.norm(corners[groups["hole"]] - 0.5, axis=2) - 0.3) < 1e-6).all()
    assert not groups["hole"].flags.writeable
    assert same_groups(mesh.with_info(note=1), mesh)


def test_mesh_checks_its_groups():
    m = Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]])
    assert m.boundary_groups == {} and "groups" not in repr(m)
    given = {"a": np.array([2, 0])}
    g = m.with_boundary_groups(given)
    assert g.boundary_groups["a"].tolist() == [0, 2] and given["a"].tolist() == [2, 0]
    assert m.boundary_groups == {}  # the input is unchanged
    with pytest.raises(NdmeshError, match="do not exist"):
        m.with_boundary_groups({"a": [3]})
    with pytest.raises(NdmeshError, match="integer"):
        m.with_boundary_groups({"a": [0.5]})


def test_sliver_removal_names_the_new_facets():
    domain = part(3)
    mesh = ndmesh.generate(domain, 0.3, slivers=False)
    out = ndmesh.slivers.remove(mesh, domain, h=0.3)
    assert list(out.boundary_groups) == list(mesh.boundary_groups)
    every = np.sort(np.concatenate(list(out.boundary_groups.values())))
    assert np.array_equal(every, np.arange(len(out.boundary_facets())))


# -- meshio and files -----------------------------------------------------------------------
def test_to_meshio_gives_cell_sets(mesh):
    m = mesh.to_meshio(cell_data={"v": mesh.volumes()})
    assert [b.type for b in m.cells] == [
        {2: "triangle", 3: "tetra"}[mesh.dim],
        {2: "line", 3: "triangle"}[mesh.dim],
    ]
    assert np.array_equal(m.cells[1].data, mesh.boundary_facets())
    for name, idx in mesh.boundary_groups.items():
        assert len(m.cell_sets[name][0]) == 0 and np.array_equal(m.cell_sets[name][1], idx)
    assert np.isnan(m.cell_data["v"][1]).all()
    back, _ = ndmesh.io.meshio_io.from_meshio(m)
    assert same_groups(back, mesh)


WRITES = [
    (".vtu", {}),
    (".vtk", {}),
    (".xdmf", {}),
    (".msh", {}),
    (".msh", {"version": "4.1"}),
    (".npz", {}),
]


def _needs(suffix):
    if suffix == ".xdmf":
        needs("h5py")


@pytest.mark.parametrize(("suffix", "options"), WRITES, ids=lambda x: x or "default")
def test_groups_round_trip(tmp_path, mesh, suffix, options):
    _needs(suffix)
    named = mesh.with_boundary_groups(
        {"cylinder side" if k == "hole" else k: v for k, v in mesh.boundary_groups.items()}
    )  # a space
    path = tmp_path / f"part{suffix}"
    named.write(path, **options)
    back = ndmesh.read(path)
    assert same_groups(back, named)
    if options.get("version") != "4.1":  # 4.1 lists nodes by entity: renumbered
        assert np.array_equal(back.points, mesh.points) and np.array_equal(back.cells, mesh.cells)
        assert all(
            np.array_equal(back.boundary_groups[k], v) for k, v in named.boundary_groups.items()
        )


@pytest.mark.parametrize("options", [{}, {"version": "4.1"}], ids=["2.2", "4.1"])
def test_msh_volume_tag_is_its_own(tmp_path, mesh, options):
    path = tmp_path / "part.msh"
    mesh.write(path, **options)
    m = meshio.read(path)
    names = {tuple(v.tolist()): k for k, v in m.field_data.items()}
    phys = m.cell_data["gmsh:physical"]
    volume = {int(t) for b, t in zip(m.cells, phys) if b.dim == mesh.dim for t in np.unique(t)}
    facets = {int(t) for b, t in zip(m.cells, phys) if b.dim == mesh.dim - 1 for t in np.unique(t)}
    assert len(volume) == 1 and not volume & facets
    assert names[(volume.pop(), mesh.dim)] == "domain"
    assert sorted(names[(t, mesh.dim - 1)] for t in facets) == sorted(mesh.boundary_groups)


def test_formats_without_groups_say_so(tmp_path, mesh, caplog):
    with caplog.at_level(logging.INFO, logger="ndmesh"):
        mesh.write(tmp_path / "part.mesh")
    assert "hold no boundary groups" in caplog.text
    assert ndmesh.read(tmp_path / "part.mesh").boundary_groups == {}


def test_foreign_files_and_older_ndmesh_files(tmp_path, mesh):
    facets = mesh.boundary_facets()
    kind, facet = {2: ("triangle", "line"), 3: ("tetra", "triangle")}[mesh.dim]
    points = np.column_stack([mesh.points, np.zeros((len(mesh.points), 3 - mesh.dim))])
    # An older ndmesh file: boundary_id on the facet block, no names.
    ids = np.arange(len(facets)) % 2
    old = meshio.Mesh(
        points,
        [(kind, mesh.cells), (facet, facets)],
        cell_data={"boundary_id": [np.full(len(mesh.cells), -1), ids]},
    )
    old.write(tmp_path / "old.vtu")
    back = ndmesh.read(tmp_path / "old.vtu")
    assert {k: v.tolist() for k, v in back.boundary_groups.items()} == {
        "boundary_0": np.flatnonzero(ids == 0).tolist(),
        "boundary_1": np.flatnonzero(ids == 1).tolist(),
    }
    # Cell sets that also hold an interior facet (an interface): it is left out.
    outer = {tuple(sorted(f)) for f in facets.tolist()}
    inner = next(
        f for f in ndmesh.simplices.facets(mesh.cells) if tuple(sorted(f.tolist())) not in outer
    )
    other = meshio.Mesh(
        points,
        [(kind, mesh.cells), (facet, np.vstack([facets[:3], inner]))],
        cell_sets={"wall": [np.zeros(0, int), np.arange(4)]},
    )
    back, _ = ndmesh.io.meshio_io.from_meshio(other)
    assert back.boundary_groups["wall"].tolist() == [0, 1, 2]


# -- scikit-fem -----------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".msh", ".msh 4.1", ".vtu", ".vtk", ".xdmf"])
def test_scikit_fem_reads_the_names(tmp_path, mesh, suffix):
    skfem = needs("skfem")
    suffix, _, version = suffix.partition(" ")
    _needs(suffix)
    path = tmp_path / f"part{suffix}"
    mesh.write(path, **({"version": version} if version else {}))
    s = (skfem.MeshTri if mesh.dim == 2 else skfem.MeshTet).load(str(path))
    assert list(s.boundaries) == list(mesh.boundary_groups)
    facets = mesh.boundary_facets()
    for name, idx in mesh.boundary_groups.items():
        assert facet_keys(s.p.T, s.facets[:, s.boundaries[name]].T) == facet_keys(
            mesh.points, facets[idx]
        )
    assert s.subdomains is None or list(s.subdomains) == ["domain"]  # no bogus subdomain
    from skfem.io.meshio import from_meshio

    assert list(from_meshio(mesh.to_meshio()).boundaries) == list(mesh.boundary_groups)


# -- the command line -------------------------------------------------------------------------
def test_convert_keeps_the_groups_and_says_so(tmp_path, mesh, capsys):
    from ndmesh.cli import main

    mesh.write(tmp_path / "a.msh")
    assert main(["convert", str(tmp_path / "a.msh"), str(tmp_path / "b.vtu")]) == 0
    out = capsys.readouterr().out
    assert f"boundary groups {len(mesh.boundary_groups)} (inlet " in out and "hole" in out
    assert same_groups(ndmesh.read(tmp_path / "b.vtu"), mesh)
    assert main(["convert", "-q", str(tmp_path / "b.vtu"), str(tmp_path / "c.mesh")]) == 0
    err = capsys.readouterr().err
    assert "hold no boundary groups" in err
    assert main(["info", str(tmp_path / "b.vtu")]) == 0
    assert "groups:    " in capsys.readouterr().out
