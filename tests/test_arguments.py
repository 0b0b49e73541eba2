"""ndmesh.arguments: every bad argument of generate is an ndmesh error naming it."""

import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import ndmesh
from ndmesh import arguments
from ndmesh.errors import ArgumentError, GeometryError, NdmeshError, SizeError

BAD = [
    ("h", "0.2", SizeError),
    ("h", True, SizeError),
    ("h", np.bool_(True), SizeError),
    ("h", 0, SizeError),
    ("h", -0.1, SizeError),
    ("h", math.nan, SizeError),
    ("h", math.inf, SizeError),
    ("h", None, SizeError),
    ("h", [0.1], SizeError),
    ("h", 1j, SizeError),
    ("fixed_points", [[0.0, 0.0, 0.0]], GeometryError),
    ("fixed_points", [[0.0, math.nan]], GeometryError),
    ("fixed_points", [[0.0, math.inf]], GeometryError),
    ("fixed_points", [["0", "1"]], GeometryError),
    ("fixed_points", [[0.0, 1.0], [2.0]], GeometryError),
    ("fixed_points", [[True, False]], GeometryError),
    ("fixed_points", "ab", GeometryError),
    ("fixed_points", np.zeros((2, 2, 2)), GeometryError),
    ("fixed_points", [[1j, 0]], GeometryError),
    ("seed", -1, ArgumentError),
    ("seed", 1.5, ArgumentError),
    ("seed", 2.0, ArgumentError),
    ("seed", "3", ArgumentError),
    ("seed", True, ArgumentError),
    ("seed", np.int64(-4), ArgumentError),
    ("seed", None, ArgumentError),
    ("seed", [1, 2], ArgumentError),
    ("max_iter", "ten", ArgumentError),
    ("max_iter", 0, ArgumentError),
    ("max_iter", -3, ArgumentError),
    ("max_iter", 10.5, ArgumentError),
    ("max_iter", False, ArgumentError),
    ("time_limit", "abc", ArgumentError),
    ("time_limit", 0, ArgumentError),
    ("time_limit", -1.0, ArgumentError),
    ("time_limit", math.nan, ArgumentError),
    ("time_limit", math.inf, ArgumentError),
    ("time_limit", True, ArgumentError),
    ("callback", 3, ArgumentError),
    ("callback", "print", ArgumentError),
    ("max_points", 0, ArgumentError),
    ("max_points", 1e6, ArgumentError),
    ("max_points", "many", ArgumentError),
    ("max_points", None, ArgumentError),
    ("slivers", "no", ArgumentError),
    ("slivers", 0, ArgumentError),
    ("slivers", None, ArgumentError),
    ("min_dihedral", "abc", ArgumentError),
    ("min_dihedral", 0, ArgumentError),
    ("min_dihedral", 70, ArgumentError),
    ("min_dihedral", 120.0, ArgumentError),
    ("min_dihedral", -5, ArgumentError),
    ("min_dihedral", math.nan, ArgumentError),
    ("min_dihedral", True, ArgumentError),
]


def call(name, value, d=2):
    kwargs = {"h": 0.1, name: value}
    h = kwargs.pop("h")
    return arguments.checked(d, h, **kwargs)


@pytest.mark.parametrize(("name", "value", "error"), BAD, ids=[f"{n}={v!r}" for n, v, _ in BAD])
def test_bad_value_is_refused_with_a_message_naming_it(name, value, error):
    with pytest.raises(error) as info:
        call(name, value)
    assert isinstance(info.value, NdmeshError)
    message = str(info.value)
    assert message.startswith(name), message
    assert len(message.splitlines()) == 1 and len(message) < 300


def test_the_per_argument_function_raises_the_same_error():
    for name, value, error in BAD:
        check = getattr(arguments, f"{name}_value")
        with pytest.raises(error):
            check(value, 2) if name == "fixed_points" else check(value)


def h_of(p):
    return 0.1 + 0.0 * p[:, 0]


GOOD = [
    ("h", 0.2),
    ("h", 1),
    ("h", np.float32(0.5)),
    ("h", Fraction(1, 4)),
    ("h", h_of),
    ("seed", 0),
    ("seed", 2**70),
    ("seed", np.uint8(7)),
    ("max_iter", None),
    ("max_iter", 1),
    ("max_iter", np.int16(50)),
    ("time_limit", None),
    ("time_limit", 0.5),
    ("time_limit", 3),
    ("callback", None),
    ("callback", print),
    ("max_points", 1),
    ("max_points", 10**9),
    ("slivers", True),
    ("slivers", np.bool_(False)),
    ("min_dihedral", None),
    ("min_dihedral", 30),
    ("min_dihedral", 69.9),
    ("min_dihedral", np.float64(0.1)),
    ("fixed_points", None),
]


@pytest.mark.parametrize(("name", "value"), GOOD, ids=[f"{n}={v!r}" for n, v in GOOD])
def test_good_value_passes_through_unchanged(name, value):
    out = call(name, value)[name]
    if callable(value) or value is None:
        assert out is value
    else:
        assert out == value and type(out) in (int, float, bool)


def test_a_generator_seed_is_the_same_object():
    rng = np.random.default_rng(5)
    assert arguments.checked(3, 0.1, seed=rng)["seed"] is rng


def test_defaults_match_generate():
    import inspect

    from ndmesh import generate

    engine = inspect.signature(generate).parameters
    ours = inspect.signature(arguments.checked).parameters
    for name, p in ours.items():
        if p.kind is p.KEYWORD_ONLY:
            assert engine[name].default == p.default, name
    # Every argument but the domain and the Settings record is checked here.
    assert set(ours) - {"d"} == set(engine) - {"domain", "settings"}


@pytest.mark.parametrize("d", [2, 3, 4])
def test_fixed_points_become_a_new_float_array(d):
    given = [list(range(d)), [0] * d]
    out = arguments.checked(d, 0.1, fixed_points=given)["fixed_points"]
    assert out.dtype == np.float64 and out.shape == (2, d) and out.flags.c_contiguous
    np.testing.assert_array_equal(out, np.array(given, dtype=float))
    single = arguments.fixed_points_value(np.ones(d, dtype=np.int32), d)
    assert single.shape == (1, d)
    assert arguments.fixed_points_value([], d).shape == (0, d)


def test_input_array_is_not_changed():
    given = np.arange(6.0).reshape(3, 2)
    before = given.copy()
    out = arguments.fixed_points_value(given, 2)
    assert out is not given
    out[0, 0] = 99.0
    np.testing.assert_array_equal(given, before)


def test_message_shows_the_value_given():
    with pytest.raises(ArgumentError, match="'ten'"):
        arguments.max_iter_value("ten")
    with pytest.raises(SizeError, match=r"'0\.2' \(str\)"):
        arguments.h_value("0.2")
    with pytest.raises(ArgumentError, match="-1"):
        arguments.seed_value(-1)
    long = "x" * 10_000
    with pytest.raises(ArgumentError) as info:
        arguments.seed_value(long)
    assert len(str(info.value)) < 200


def test_the_first_bad_argument_in_signature_order_is_reported():
    with pytest.raises(SizeError):
        arguments.checked(2, "0.1", seed=-1)
    with pytest.raises(ArgumentError, match="^seed"):
        arguments.checked(2, 0.1, seed=-1, max_iter="x")


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_strict_must_be_a_flag(bad):
    with pytest.raises(ArgumentError, match="strict"):
        arguments.checked(2, 0.1, strict=bad)


@pytest.mark.parametrize("shape", [
    "ndmesh.Box([0, 0, 0], [1, 1, 1])",
    "ndmesh.Cylinder([0, 0, 0], [0, 0, 1], 0.5, 1.0)",
    "ndmesh.Box([0, 0, 0], [1, 1, 1]) - ndmesh.Ball([1, 1, 1], 0.5)",
    "ndmesh.Box([0, 0, 0, 0], [1, 1, 1, 1])",
    # a 48-triangle cube: refused before its distance grid (160 MB) is built
    "ndmesh.Surface(*__import__('surface_shapes').cube(2))",
])
def test_a_tiny_h_is_refused_before_the_features_are_sampled(shape):
    """A Box at h=1e-7 sampled 1e7 points along its edges before the lattice guard
    (a cylinder's rims at 1e-8 needed 2.3 GB; a 4-D box's 2-face curves 11.9 GB)."""
    import subprocess
    import sys

    code = (
        "import ndmesh\n"
        "try:\n"
        f"    ndmesh.generate({shape}, 1e-8)\n"
        "except ndmesh.SizeError as e:\n"
        "    print('SizeError', 'max_points' in str(e))\n"
        "peak = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
        "print(int(peak.split()[1]) // 1024)\n"  # kB -> MB; ru_maxrss would count the parent
    )
    here = str(Path(__file__).parent)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                         cwd=here, check=False)
    first, rss = out.stdout.split("\n")[:2]
    assert first == "SizeError True"
    assert int(rss) < 200  # MB


@pytest.mark.parametrize("f, match", [
    (lambda p: np.full(len(p), -np.inf), "finite"),
    (lambda p: np.full(len(p), np.inf), "finite"),
    (lambda p: np.where(p[:, 0] > 0, np.inf, -np.inf), "finite"),
    (lambda p: (p**2).sum(axis=1) < 1, "bool"),
    (lambda p: np.array(["x"] * len(p)), "real numbers"),
    (lambda p: np.where(np.abs(p[:, 0] - 0.123) < 1e-3, np.nan, (p**2).sum(axis=1) - 1), "finite"),
])
def test_a_bad_implicit_is_refused(f, match):
    """-inf everywhere meshed a region 40,000 units wide; booleans gave no cells; a NaN that
    the 64-point probe missed passed."""
    with pytest.raises(GeometryError, match=match):
        ndmesh.generate(ndmesh.Implicit(f, [[-1.2, -1.2], [1.2, 1.2]]), 0.05)


def test_a_bbox_that_cuts_the_domain_is_refused():
    disk = ndmesh.Implicit(lambda p: (p**2).sum(axis=1) - 1, [[-1, -1], [0.5, 1]])
    with pytest.raises(GeometryError, match="bounding box"):
        ndmesh.generate(disk, 0.1)


class _NanStrip(ndmesh.Geometry):
    """A custom Geometry (not an Implicit): the unit disk, NaN on a strip 2e-3 wide."""

    dim = 2
    bbox = np.array([[-1.2, -1.2], [1.2, 1.2]])

    def distance(self, p):
        d = np.sqrt((p**2).sum(axis=1)) - 1
        return np.where(np.abs(p[:, 0] - 0.123) < 1e-3, np.nan, d)


def test_a_custom_geometry_with_a_nan_the_probe_misses_is_refused():
    """Issue 26: a custom Geometry whose distance is NaN where the 64-point probe does not
    look was accepted; every evaluation in the loop is checked now."""
    with pytest.raises(GeometryError, match="NaN or inf"):
        ndmesh.generate(_NanStrip(), 0.05, seed=0)


class _Untouchable(ndmesh.Geometry):
    """A geometry that must not be evaluated: generate checks its arguments first."""

    dim = 2
    bbox = np.array([[-1.0, -1.0], [1.0, 1.0]])

    def distance(self, p):
        raise AssertionError("the domain was evaluated before the arguments were checked")


ISSUE_26 = [("h", "0.2"), ("h", True), ("seed", -1), ("seed", 1.5), ("seed", "3"),
            ("max_iter", "ten"), ("time_limit", "abc"), ("min_dihedral", "abc")]


@pytest.mark.parametrize(("name", "value"), ISSUE_26, ids=[f"{n}={v!r}" for n, v in ISSUE_26])
def test_generate_refuses_the_arguments_of_issue_26_before_it_builds_anything(name, value):
    """Issue 26's argument cases, through generate itself: h='0.2' and h=True were accepted,
    the others gave a Python traceback."""
    kwargs = {"h": 0.3, name: value}
    h = kwargs.pop("h")
    with pytest.raises(NdmeshError, match=f"^{name} must be") as info:
        ndmesh.generate(_Untouchable(), h, **kwargs)
    assert repr(value) in str(info.value)


@pytest.mark.parametrize(("h", "error"), [(1.4461054819807864e-161, SizeError),
                                          (2.225073858507203e-309, SizeError),
                                          (1.0378986153331004e308, GeometryError),
                                          (6.919324102220669e307, GeometryError)])
def test_an_absurd_h_is_an_ndmesh_error_not_an_overflow(h, error):
    """The long fuzz profile: the lattice's size estimate overflowed at h=1.4e-161 and
    2.2e-309 (subnormal), its steps and points at h=1e308 and 7e307 (RuntimeWarnings,
    errors under -W error)."""
    with pytest.raises(error, match="max_points" if error is SizeError else "empty"):
        ndmesh.generate(ndmesh.Ball([0.0, 0.0], 1.0), h)
