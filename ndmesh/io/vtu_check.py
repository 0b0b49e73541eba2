"""Compressed VTU data is inflated block by block, within its declared sizes, before meshio.

A VTU file written with a compressor (meshio's default: zlib) holds each
binary ``DataArray`` as base64 text: a header ``[blocks, block size, last
block size, compressed sizes...]`` and the compressed blocks. meshio inflates
every block without a limit, so 1.6 MB of text can become gigabytes.
:func:`check_vtu_inflation` adds the declared sizes (at most
:func:`ndmesh.io.guards.inflation_limit` of the file size) and inflates each
block into at most its declared size plus one byte, with constant memory;
a block that would grow beyond is refused. Only inline ``format="binary"``
arrays are checked (meshio writes those); ``appended`` data is left to meshio.
"""

import base64
import binascii
import lzma
import re
import zlib

import numpy as np

from ..errors import MeshIOError
from .guards import inflation_limit

DECOMPRESSORS = {
    b"vtkZLibDataCompressor": zlib.decompressobj,
    b"vtkLZMADataCompressor": lzma.LZMADecompressor,
}
HEADER_TYPES = {b"UInt32": 4, b"UInt64": 8}


def _chars(n_bytes):
    """Base64 characters that encode ``n_bytes`` bytes."""
    return -(-n_bytes // 3) * 4


def _attribute(tag, name):
    m = re.search(rb"\b" + name + rb'\s*=\s*"([^"]*)"', tag)
    return m.group(1) if m else None


def check_vtu_inflation(path):
    """Refuse a compressed VTU whose data inflates beyond its declared sizes or the limit.

    Parameters
    ----------
    path : str

    Raises
    ------
    MeshIOError
        A block inflating past its declared size, declared sizes above the
        limit, or a header that is not base64 of the right length.
    """
    with open(path, "rb") as f:
        raw = f.read()
    root = re.search(rb"<VTKFile\b[^>]*>", raw)
    if root is None:
        return  # not VTK XML: meshio says so
    make = DECOMPRESSORS.get(_attribute(root.group(0), b"compressor"))
    item = HEADER_TYPES.get(_attribute(root.group(0), b"header_type") or b"UInt32")
    if make is None or item is None:
        return  # uncompressed, or a header meshio refuses itself
    big = _attribute(root.group(0), b"byte_order") == b"BigEndian"
    dtype = np.dtype(f"{'>' if big else '<'}u{item}")
    limit, total = inflation_limit(len(raw)), 0
    for m in re.finditer(rb"<DataArray\b([^>]*)>([^<]*)</DataArray>", raw):
        if _attribute(m.group(1), b"format") != b"binary":
            continue
        text = b"".join(m.group(2).split())
        try:
            total += _check_array(text, item, dtype, make, path)
        except (binascii.Error, ValueError) as exc:
            raise MeshIOError(f"{path}: a compressed DataArray is corrupt: {exc}") from exc
        if total > limit:
            raise MeshIOError(
                f"{path}: the compressed arrays declare {total / 2**20:.1f} MiB, above the "
                f"limit of {limit / 2**20:.0f} MiB for a {len(raw) / 2**20:.2f} MiB file "
                "(ndmesh.io.guards.inflation_limit); refused as a likely zip bomb"
            )


def _check_array(text, item, dtype, make, path):
    """Inflate one array's blocks with bounded output; return its declared size."""
    first = base64.b64decode(text[: _chars(item)])[:item]
    if len(first) < item:
        raise ValueError("no block header")
    blocks = int(np.frombuffer(first, dtype)[0])
    n_header = item * (3 + blocks)
    if _chars(n_header) > len(text):
        raise MeshIOError(
            f"{path}: a compressed DataArray declares {blocks} blocks, more than its "
            f"{len(text)} characters can hold"
        )
    header = np.frombuffer(base64.b64decode(text[: _chars(n_header)])[:n_header], dtype)
    block, last = int(header[1]), int(header[2])
    sizes = header[3:].astype(object)
    body = base64.b64decode(text[_chars(n_header) :])
    declared = block * (blocks - 1) + (last or block) if blocks else 0
    at = 0
    for k, size in enumerate(sizes):
        allowed = (last or block) if k == blocks - 1 else block
        out = make().decompress(body[at : at + size], max_length=allowed + 1)
        if len(out) > allowed:
            raise MeshIOError(
                f"{path}: compressed block {k} of a DataArray inflates beyond its declared "
                f"{allowed} bytes; refused as corrupt or a zip bomb"
            )
        at += size
    return declared
