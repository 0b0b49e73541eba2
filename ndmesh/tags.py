"""Boundary patch tags: which surface patch or primitive each boundary facet lies on.

FEM users set boundary conditions per patch. :func:`boundary_tags` gives every
facet of ``mesh.boundary_facets()`` an integer id:

* a :class:`~ndmesh.Surface` contributes one id per patch (a connected region
  of input faces between feature edges), found from the input face nearest
  the facet centroid;
* a CSG tree contributes the ids of its leaves in order (``a`` before ``b``),
  the leaf being the one whose ``|distance|`` is smallest at the centroid;
* a :class:`~ndmesh.Box` has one id per face (``2k`` for the lower face
  normal to axis ``k``, ``2k + 1`` for the upper one), a
  :class:`~ndmesh.Cylinder` three (side, bottom cap, top cap), and so has an
  :class:`~ndmesh.Extrusion` (side, the cap at ``z0``, the cap at ``z1``);
  any other primitive one.

:func:`group_names` names the ids in the same order: a box's faces ``x-``,
``x+``, ``y-``, ... (``2k`` and ``2k + 1``), a cylinder's ``cylinder side``,
``cylinder bottom`` and ``cylinder top`` (an extrusion's ``extrusion side``,
``extrusion bottom``, ``extrusion top``), a surface's ``surface patch <k>``,
any other primitive its class name in lower case (``ball``). A name given
with :meth:`Geometry.named <ndmesh.geometry.base.Geometry.named>` replaces
these; naming changes no id. :func:`boundary_groups` gathers the facets by
name (patches of the same name make one group): what ``generate`` stores in
``mesh.boundary_groups``. :func:`patch_names` is the older, numbered form.
"""

import numpy as np

from .errors import NdmeshError
from .geometry.base import Geometry
from .geometry.csg import _Binary
from .geometry.primitives import Box, Cylinder
from .geometry.surface import Surface
from .geometry.sweeps import Extrusion
from .geometry.transform import Transformed
from .mesh import grouped


def _leaves(geom, back=None, scale=1.0):
    """``(leaf, back, scale)`` for each leaf of a CSG tree.

    ``back`` maps world points to the leaf's own coordinates (``None`` for the
    identity) and ``scale`` turns the leaf's distances into world ones.
    """
    if isinstance(geom, _Binary):
        return _leaves(geom.a, back, scale) + _leaves(geom.b, back, scale)
    if isinstance(geom, Transformed):
        outer = back

        def inner(p, t=geom, outer=outer):
            return t._back(p if outer is None else outer(p))

        return _leaves(geom.base, inner, scale * geom.s)
    return [(geom, back, scale)]


def _local_patches(leaf, p):
    """Patch ids of the points ``p`` within one leaf, and the leaf's patch count."""
    if isinstance(leaf, Surface):
        return leaf.patch_ids(p), leaf.n_patches
    if isinstance(leaf, Box):
        c, r = leaf.bbox.mean(axis=0), 0.5 * np.ptp(leaf.bbox, axis=0)
        axis = (np.abs(p - c) - r).argmax(axis=1)
        upper = p[np.arange(len(p)), axis] > c[axis]
        return 2 * axis + upper, 2 * leaf.dim
    if isinstance(leaf, Cylinder):
        v = p - leaf.center
        z = v @ leaf.axis
        r = np.linalg.norm(v - z[:, None] * leaf.axis, axis=1)
        cap = np.abs(z) - 0.5 * leaf.height > r - leaf.radius
        return np.where(cap, np.where(z > 0, 2, 1), 0), 3
    if isinstance(leaf, Extrusion):
        return leaf.patch_ids(p), 3
    return np.zeros(len(p), dtype=np.int64), 1


def _leaf_names(leaf, described=False):
    if isinstance(leaf, Surface):
        return [f"surface patch {k}" for k in range(leaf.n_patches)]
    if isinstance(leaf, Box):
        faces = [f"{'xyzw'[k] if k < 4 else k}{s}" for k in range(leaf.dim) for s in "-+"]
        return [f"box {f}" for f in faces] if described else faces
    if isinstance(leaf, Cylinder):
        return ["cylinder side", "cylinder bottom", "cylinder top"]
    if isinstance(leaf, Extrusion):
        return ["extrusion side", "extrusion bottom", "extrusion top"]
    return [type(leaf).__name__.lower()]


def _names(geom, described=False):
    """The name of each patch id of ``geom``: names given by ``named()`` win."""
    if geom._patch_labels is not None:
        return list(geom._patch_labels)
    if isinstance(geom, _Binary):
        return _names(geom.a, described) + _names(geom.b, described)
    if isinstance(geom, Transformed):
        return _names(geom.base, described)
    return _leaf_names(geom, described)


def group_names(domain):
    """The boundary group name of each patch id of :func:`boundary_tags`, in id order.

    Parameters
    ----------
    domain : Geometry

    Returns
    -------
    list of str
        One per id; a name repeats when two patches share it (two balls, or
        names given so with ``named()``), and those patches form one group.

    Examples
    --------
    >>> import ndmesh
    >>> group_names(ndmesh.Box([0, 0], [1, 1]) - ndmesh.Ball([1, 1], 0.5).named("hole"))
    ['x-', 'x+', 'y-', 'y+', 'hole']
    """
    return _names(_checked(domain))


def patch_names(domain):
    """``"<id>: <name>"`` for each id of :func:`boundary_tags` (a box's faces say ``box x-``).

    Names repeat when a primitive appears twice; the id is the position.
    """
    names = _names(_checked(domain), described=True)
    return [f"{i}: {n}" for i, n in enumerate(names)]


def _checked(domain):
    if not isinstance(domain, Geometry):
        raise NdmeshError(f"boundary_tags needs the Geometry the mesh was made from, got "
                          f"{type(domain).__name__}")
    return domain


def boundary_tags(mesh, domain, *, facets=None):
    """Patch id of every boundary facet.

    Parameters
    ----------
    mesh : Mesh
    domain : Geometry
        The geometry the mesh was generated from.
    facets : (b, d) int, optional
        The facets to tag; ``mesh.boundary_facets()`` by default.

    Returns
    -------
    (b,) int64
        Ids from 0; see the module notes and :func:`patch_names`.

    Examples
    --------
    >>> import ndmesh
    >>> box = ndmesh.Box([0, 0, 0], [1, 1, 1])
    >>> m = ndmesh.generate(box, 0.5, slivers=False)  # doctest: +SKIP
    >>> sorted(set(boundary_tags(m, box).tolist()))  # doctest: +SKIP
    [0, 1, 2, 3, 4, 5]
    """
    domain = _checked(domain)
    if domain.dim != mesh.dim:
        raise NdmeshError(f"a {mesh.dim}-D mesh cannot be tagged with a {domain.dim}-D domain")
    facets = mesh.boundary_facets() if facets is None else np.asarray(facets, dtype=np.int64)
    c = mesh.points[facets].mean(axis=1)
    leaves = _leaves(domain)
    dist = np.empty((len(leaves), len(c)))
    for i, (leaf, back, scale) in enumerate(leaves):
        dist[i] = scale * np.abs(leaf.distance(c if back is None else back(c)))
    which = dist.argmin(axis=0)
    tags = np.empty(len(c), dtype=np.int64)
    offset = 0
    for i, (leaf, back, _) in enumerate(leaves):
        sel = np.flatnonzero(which == i)
        q = c[sel] if back is None else back(c[sel])
        local, count = _local_patches(leaf, q)
        tags[sel] = offset + local
        offset += count
    return tags


def boundary_groups(mesh, domain):
    """The named boundary groups of ``mesh``, as ``generate`` stores them.

    Parameters
    ----------
    mesh : Mesh
    domain : Geometry
        The geometry the mesh was generated from.

    Returns
    -------
    dict of str to (k,) int64
        Group name (:func:`group_names`) to the sorted indices of its facets
        in ``mesh.boundary_facets()``; groups without a facet are left out.
    """
    return grouped(boundary_tags(mesh, domain), group_names(domain))
