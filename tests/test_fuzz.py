"""Fuzzing: bad input gives an ndmesh error, never another exception, a hang or a blow-up.

Four targets: random CSG trees of balls and boxes in 2-D, 3-D and 4-D at
random h and seeds (a valid mesh or an ndmesh error), the arguments of
:func:`ndmesh.generate`, the mesh readers
(:func:`ndmesh.read`) and the surface readers (header checks of
:mod:`ndmesh.io.guards`, then :meth:`ndmesh.geometry.surface.Surface.from_file`).
Inputs are random values and bytes, and small valid files with random
mutations (bytes flipped, inserted, deleted, the file cut short).

Profiles, chosen by the environment variable ``NDMESH_FUZZ``:

- ``fast`` (the default, for CI): a few dozen derandomised examples per
  test, the whole file in about 30 s;
- ``long``: random examples, thousands per test of the arguments and the
  readers and hundreds per CSG test (:func:`examples`; about 25 minutes), e.g.
  ``NDMESH_FUZZ=long python -m pytest -W error tests/test_fuzz.py``. A
  failing example is printed by hypothesis; add it to the test as
  ``@example(...)`` once fixed.

Each read runs under a timer (:data:`HANG_SECONDS`; a CSG case,
:data:`CSG_HANG_SECONDS`) and a cap on the address space
(:data:`MEMORY_HEADROOM` above what the process uses), so a hang or a huge
allocation fails the test instead of stalling the machine.
"""

import contextlib
import importlib.util
import os
import resource
import signal
import warnings

import meshio
import numpy as np
import pytest
from extras import needs
from hostile_files import tetra_off, tetra_ply

needs("hypothesis")

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import ndmesh
from ndmesh import arguments
from ndmesh.errors import ConvergenceWarning, NdmeshError
from ndmesh.geometry.surface import Surface
from ndmesh.mesh import Mesh

PROFILE = os.environ.get("NDMESH_FUZZ", "fast")
settings.register_profile(
    "fast", max_examples=25, deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long", max_examples=3000, deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
if PROFILE not in ("fast", "long"):
    raise ValueError(f"NDMESH_FUZZ must be 'fast' or 'long', got {PROFILE!r}")
FUZZ = settings.get_profile(PROFILE)
HANG_SECONDS = 10
CSG_HANG_SECONDS = 120  # a CSG case runs under time_limit=30 s; four times that is a hang
MEMORY_HEADROOM = 3 * 2**30


def examples(fast, long):
    """Examples per test that meshes a domain (0.01-5 s each, the readers' 1-10 ms):
    ``fast`` in the fast profile, ``long`` in the long one (about 25 minutes in all)."""
    return fast if PROFILE == "fast" else long


class Hang(Exception):
    """A reader ran longer than HANG_SECONDS."""


@contextlib.contextmanager
def bounded(seconds=HANG_SECONDS):
    """Fail on a hang (SIGALRM) and make huge allocations a MemoryError (RLIMIT_AS)."""

    def alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    with open("/proc/self/statm") as f:
        used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = used + MEMORY_HEADROOM
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    previous = signal.signal(signal.SIGALRM, alarm)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def ndmesh_error_or_result(call, *args, **kwargs):
    """``call(...)``; an NdmeshError is fine, any other exception fails the test."""
    with bounded():
        try:
            return call(*args, **kwargs)
        except NdmeshError:
            return None


# -- arguments of generate -----------------------------------------------------------

JUNK = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.binary(max_size=4),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-(2**70), 2**70),
    st.complex_numbers(max_magnitude=10), st.lists(st.integers(-2, 2), max_size=3),
    st.just(np.float64("nan")), st.just(np.int64(-1)), st.just(np.array([0.3])),
    st.just(object()), st.just(print), st.dictionaries(st.text(max_size=2), st.integers(),
                                                       max_size=1),
)


def _h_graded(p):
    return 0.3 + 0.1 * np.abs(p[:, 0])


def _h_broken(p):
    return -np.ones(len(p))


def _h_nan(p):
    return np.full(len(p), np.nan)


def _h_wrong_shape(p):
    return np.ones((len(p), 2))


def _h_raises(p):
    raise ZeroDivisionError("user bug")  # a user's error: passes through as it is


ARGUMENTS = {
    # Good values are kept small so a run that succeeds takes well under a second.
    "h": st.one_of(st.floats(0.25, 0.6), st.sampled_from([_h_graded, _h_broken, _h_nan,
                                                         _h_wrong_shape]), JUNK),
    "fixed_points": st.one_of(
        st.none(),
        st.lists(st.lists(st.floats(-1.5, 1.5), min_size=2, max_size=2), max_size=3),
        st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3),
                 max_size=2),
        JUNK,
    ),
    "seed": st.one_of(st.integers(0, 2**64), st.just(np.random.default_rng(1)), JUNK),
    "max_iter": st.one_of(st.integers(1, 5), JUNK.filter(lambda v: v is not None)),
    "time_limit": st.one_of(st.none(), st.floats(0.01, 2.0), JUNK),
    "callback": st.one_of(st.none(), st.just(lambda state: state.iteration > 2), JUNK),
    "max_points": st.one_of(st.integers(1, 3000), JUNK),
    "slivers": st.one_of(st.booleans(), JUNK),
    "min_dihedral": st.one_of(st.none(), st.floats(-10, 100), JUNK),
}


def _draw_arguments(data):
    names = data.draw(st.sets(st.sampled_from(sorted(ARGUMENTS)), max_size=4), label="bad")
    kwargs = {"max_iter": 3, "max_points": 3000}
    for name in sorted(names):
        kwargs[name] = data.draw(ARGUMENTS[name], label=name)
    h = kwargs.pop("h", 0.4)
    return h, kwargs


def _generate_checked(domain, h, **kwargs):
    """generate as it will run once it calls arguments.checked first (the lead's wiring)."""
    good = arguments.checked(domain.dim, h, **kwargs)
    return ndmesh.generate(domain, good.pop("h"), **good)


def _run_generate(call, h, kwargs):
    domain = ndmesh.Ball([0.0, 0.0], 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        try:
            mesh = ndmesh_error_or_result(call, domain, h, **kwargs)
        except ZeroDivisionError:
            return
    if mesh is not None:
        assert isinstance(mesh, Mesh) and (mesh.volumes() > 0).all()


@FUZZ
@given(st.data())
def test_generate_with_checked_arguments_raises_only_ndmesh_errors(data):
    h, kwargs = _draw_arguments(data)
    _run_generate(_generate_checked, h, kwargs)


@settings(FUZZ, max_examples=examples(15, 3000))
@given(st.data())
def test_generate_raises_only_ndmesh_errors(data):
    h, kwargs = _draw_arguments(data)
    _run_generate(ndmesh.generate, h, kwargs)


# -- random CSG trees ------------------------------------------------------------------


@st.composite
def csg_trees(draw, dim):
    """A random CSG tree of 2-4 balls and boxes in ``[-1, 1]^dim`` and an h (a few hundred cells)."""
    def leaf():
        c = np.array(draw(st.lists(st.floats(-0.6, 0.6), min_size=dim, max_size=dim)))
        if draw(st.booleans()):
            return ndmesh.Ball(c, draw(st.floats(0.2, 0.9)))
        half = np.array(draw(st.lists(st.floats(0.15, 0.8), min_size=dim, max_size=dim)))
        return ndmesh.Box(c - half, c + half)

    shape = leaf()
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["|", "&", "-"]))
        other = leaf()
        try:  # an empty intersection is refused when it is built: keep the tree so far
            shape = shape | other if op == "|" else shape & other if op == "&" else shape - other
        except NdmeshError:
            pass
    h = draw(st.floats(*{2: (0.2, 0.4), 3: (0.3, 0.5), 4: (0.4, 0.6)}[dim]))
    return shape, h, draw(st.integers(0, 2**31 - 1))


def _csg_case(dim, data):
    """Whatever the tree, h and seed: an ndmesh error (an empty shape, the validity gate's
    InvalidMeshError) or a mesh that passes the validity checks on its own."""
    shape, h, seed = data.draw(csg_trees(dim))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # time_limit: a budget, not a hang
        with bounded(CSG_HANG_SECONDS):
            try:
                mesh = ndmesh.generate(shape, h, seed=seed, time_limit=30)
            except NdmeshError:
                mesh = None
    if mesh is not None:
        assert ndmesh.checks.validity(mesh.points, mesh.cells, shape, h=h).valid and mesh.info["valid"]


@settings(FUZZ, max_examples=examples(5, 1000))
@given(data=st.data())
def test_random_2d_csg_trees_give_a_valid_mesh_or_an_ndmesh_error(data):
    _csg_case(2, data)


@settings(FUZZ, max_examples=examples(6, 600))
@given(data=st.data())
def test_random_3d_csg_trees_give_a_valid_mesh_or_an_ndmesh_error(data):
    _csg_case(3, data)


@settings(FUZZ, max_examples=examples(3, 400))
@given(data=st.data())
def test_random_4d_csg_trees_give_a_valid_mesh_or_an_ndmesh_error(data):
    _csg_case(4, data)


# -- mesh readers ----------------------------------------------------------------------

TET = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]])
TRI = Mesh([[0, 0], [1, 0], [0, 1], [1, 1]], [[0, 1, 2], [1, 3, 2]])
MESH_SUFFIXES = [".npz", ".vtu", ".vtk", ".msh", ".mesh", ".xdmf", ".stl", ".obj"]


@pytest.fixture(scope="module")
def mesh_files(tmp_path_factory):
    """``{suffix: bytes}`` of small valid files, 2-D and 3-D, written by ndmesh."""
    folder = tmp_path_factory.mktemp("valid")
    files = []
    for mesh in (TRI, TET):
        for suffix in MESH_SUFFIXES:
            if suffix in (".stl", ".obj") and mesh.dim != 3:
                continue
            if suffix == ".xdmf" and importlib.util.find_spec("h5py") is None:
                continue  # the xdmf extra is not installed: no .xdmf file to mutate
            path = folder / f"m{mesh.dim}{suffix}"
            ndmesh.write(path, mesh)
            files.append((suffix, path.read_bytes()))
    for binary in (False,):  # ASCII variants hold numbers as text: other parsers
        for suffix, fmt in ((".vtk", "vtk"), (".msh", "gmsh22")):
            path = folder / f"ascii{suffix}"
            meshio.write(path, TET.to_meshio(), file_format=fmt, binary=binary)
            files.append((suffix, path.read_bytes()))
    return files


def mutated(data, blob):
    """``blob`` with a few random edits: flips, insertions, deletions, digit swaps, a cut."""
    blob = bytearray(blob)
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        kind = data.draw(st.sampled_from(["flip", "insert", "delete", "digit", "cut"]))
        at = data.draw(st.integers(0, max(0, len(blob) - 1)), label="at")
        if kind == "flip" and blob:
            blob[at] = data.draw(st.integers(0, 255))
        elif kind == "insert":
            blob[at:at] = data.draw(st.binary(min_size=1, max_size=8))
        elif kind == "delete":
            del blob[at : at + data.draw(st.integers(1, 16))]
        elif kind == "digit":
            blob[at:at] = data.draw(st.sampled_from([b"9999999999", b"-1", b"nan", b"1e308"]))
        else:
            del blob[at:]
    return bytes(blob)


def _read_mesh(path):
    mesh = ndmesh_error_or_result(ndmesh.read, path)
    if mesh is not None:  # whatever was read is a consistent mesh
        assert np.isfinite(mesh.points).all()
        assert len(mesh.cells) == 0 or (0 <= mesh.cells.min() and mesh.cells.max() < len(mesh.points))


@FUZZ
@given(suffix=st.sampled_from(MESH_SUFFIXES), blob=st.binary(min_size=1, max_size=512))
def test_mesh_readers_on_random_bytes(tmp_path_factory, suffix, blob):
    path = tmp_path_factory.mktemp("random") / f"f{suffix}"
    path.write_bytes(blob)
    _read_mesh(path)


@settings(FUZZ, max_examples=FUZZ.max_examples * 3)
@given(data=st.data())
def test_mesh_readers_on_mutated_files(tmp_path_factory, mesh_files, data):
    suffix, blob = data.draw(st.sampled_from(mesh_files), label="file")
    blob = mutated(data, blob)
    assume(blob)
    path = tmp_path_factory.mktemp("mutated") / f"f{suffix}"
    path.write_bytes(blob)
    _read_mesh(path)


# -- surface readers -------------------------------------------------------------------

SURFACE_SUFFIXES = [".stl", ".ply", ".obj", ".off"]


@pytest.fixture(scope="module")
def surface_files(tmp_path_factory):
    """``[(suffix, bytes)]`` of small valid closed surfaces."""
    folder = tmp_path_factory.mktemp("surfaces")
    files = [(".ply", tetra_ply()), (".ply", tetra_ply("ascii")), (".off", tetra_off())]
    for suffix, options in ((".stl", {}), (".stl", {"binary": False}), (".obj", {})):
        path = folder / f"s{len(files)}{suffix}"
        ndmesh.write(path, TET, **options)
        files.append((suffix, path.read_bytes()))
    return files


def _read_surface(path):
    ndmesh_error_or_result(lambda: Surface.from_file(path))


@FUZZ
@given(suffix=st.sampled_from(SURFACE_SUFFIXES), blob=st.binary(min_size=1, max_size=512))
def test_surface_readers_on_random_bytes(tmp_path_factory, suffix, blob):
    path = tmp_path_factory.mktemp("random") / f"s{suffix}"
    path.write_bytes(blob)
    _read_surface(path)


@settings(FUZZ, max_examples=FUZZ.max_examples * 2)
@given(data=st.data())
def test_surface_readers_on_mutated_files(tmp_path_factory, surface_files, data):
    suffix, blob = data.draw(st.sampled_from(surface_files), label="file")
    blob = mutated(data, blob)
    assume(blob)
    path = tmp_path_factory.mktemp("mutated") / f"s{suffix}"
    path.write_bytes(blob)
    _read_surface(path)


def test_a_4d_csg_that_loses_every_cell_is_a_geometry_error():
    """A 4-D ball minus a box at h=0.368 (random tree, seed 1104 of a long run): the
    triangulation had no cell inside, the bar forces divided 0 by 0 and the ODT round's
    final triangulation crashed on zero points (a raw numpy ValueError)."""
    rng = np.random.default_rng(1104)
    rng.choice([2, 3, 3, 4])
    dim = 4

    def leaf():
        c = rng.uniform(-0.6, 0.6, dim)
        if rng.random() < 0.5:
            return ndmesh.Ball(c, rng.uniform(0.2, 0.9))
        half = rng.uniform(0.15, 0.8, dim)
        return ndmesh.Box(c - half, c + half)

    shape = leaf()
    for _ in range(rng.integers(1, 4)):
        op, other = rng.choice(["|", "&", "-"]), leaf()
        try:
            shape = shape | other if op == "|" else shape & other if op == "&" else shape - other
        except NdmeshError:
            pass
    h = rng.uniform(0.35, 0.6)
    with pytest.raises(ndmesh.GeometryError, match="no cells"):
        ndmesh.generate(shape, h, seed=1104)
