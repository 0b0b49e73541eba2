"""Builders of hostile input files for the reader tests (test_guards, test_fuzz)."""

import io
import struct
import zlib

import numpy as np


def npy_bytes(array=None, *, header=None):
    """A ``.npy`` file's bytes; ``header`` overrides the declared shape and dtype."""
    buf = io.BytesIO()
    if header is None:
        np.save(buf, array, allow_pickle=False)
    else:
        np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue()


def _deflated(parts):
    """Raw deflate of the concatenated ``(bytes, repeat)`` parts, cheap for repeats.

    After a full flush the compressor references nothing before it, so the
    compressed piece of a repeated chunk can itself be repeated.
    """
    out = []
    for data, repeat in parts:
        c = zlib.compressobj(9, zlib.DEFLATED, -15)
        out.append((c.compress(data) + c.flush(zlib.Z_FULL_FLUSH)) * repeat)
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    out.append(c.flush(zlib.Z_FINISH))  # an empty final block
    return b"".join(out)


def write_zip(path, members):
    """A zip of ``{name: [(bytes, repeat), ...]}``, deflated, without zip64.

    The CRC is computed only for members under 64 MiB (else 0: a bomb need
    not be honest, and a reader must refuse it before the CRC matters).
    """
    local, central, offset = [], [], 0
    for name, parts in members.items():
        name = name.encode()
        data = _deflated(parts)
        size = sum(len(d) * r for d, r in parts)
        crc = 0
        if size < 2**26:
            crc = zlib.crc32(b"".join(d * r for d, r in parts))
        head = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0x21, crc, len(data), size,
                           len(name), 0)
        local.append(head + name + data)
        central.append(
            struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0x21, crc, len(data),
                        size, len(name), 0, 0, 0, 0, 0, offset) + name
        )
        offset += len(head) + len(name) + len(data)
    cd = b"".join(central)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(central), len(central), len(cd), offset, 0)
    with open(path, "wb") as f:
        f.write(b"".join(local) + cd + end)


def npz_bomb(path, *, chunks=64):
    """An ``.npz`` whose points array inflates to ``chunks × 24 MiB`` (64: 1.6 GB in 1.6 MB)."""
    chunk = bytes(3 * 2**23)  # 1048576 rows of 3 float64
    header = npy_bytes(header={"descr": "<f8", "fortran_order": False,
                               "shape": (chunks * 2**20, 3)})
    cells = npy_bytes(np.array([[0, 1, 2, 3]], dtype=np.int64))
    write_zip(path, {"points.npy": [(header, 1), (chunk, chunks)], "cells.npy": [(cells, 1)]})


def npz_of(path, **arrays):
    """An ``.npz`` with exactly these arrays (no checks), written by numpy."""
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def ply_header(fmt, vertices, faces):
    """The header of a PLY triangle file with the declared counts."""
    return (
        f"ply\nformat {fmt} 1.0\nelement vertex {vertices}\nproperty float x\n"
        f"property float y\nproperty float z\nelement face {faces}\n"
        "property list uchar int vertex_indices\nend_header\n"
    ).encode()


def tetra_ply(fmt="binary_little_endian"):
    """A valid PLY file of a tetrahedron's surface."""
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype="<f4")
    f = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    if fmt == "ascii":
        body = "".join(" ".join(map(str, r)) + "\n" for r in p.tolist())
        body += "".join("3 " + " ".join(map(str, r)) + "\n" for r in f)
        return ply_header(fmt, 4, 4) + body.encode()
    body = p.tobytes() + b"".join(bytes([3]) + np.array(r, dtype="<i4").tobytes() for r in f)
    return ply_header(fmt, 4, 4) + body


def tetra_off():
    """A valid OFF file of a tetrahedron's surface."""
    return (
        b"OFF\n# a tetrahedron\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
        b"3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
    )


def vtu_bomb(path, *, chunks=100):
    """A zlib-compressed VTU whose points block declares 32 KiB but inflates to ``chunks`` MiB."""
    import re

    import meshio

    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    meshio.write(path, meshio.Mesh(points, [("tetra", [[0, 1, 2, 3]])]), compression="zlib")
    c = zlib.compressobj(9)
    chunk = bytes(2**20)
    first = c.compress(chunk) + c.flush(zlib.Z_FULL_FLUSH)
    again = c.compress(chunk) + c.flush(zlib.Z_FULL_FLUSH)
    stream = first + again * (chunks - 1) + c.flush()
    header = np.array([1, 2**15, 2**15, len(stream)], dtype="<u4").tobytes()
    text = base64_text(header) + base64_text(stream)
    with open(path, "rb") as f:
        raw = f.read()
    raw = re.sub(rb"(<Points>\s*<DataArray[^>]*>)[^<]*", lambda m: m.group(1) + text, raw, count=1)
    with open(path, "wb") as f:
        f.write(raw)


def base64_text(data):
    import base64

    return base64.b64encode(data)
