"""The fingerprint harness (benchmarks/fingerprints.py): exact, deterministic, complete."""

import json

import numpy as np
import pytest

from benchmarks import fingerprints
from ndmesh.mesh import Mesh


def test_record_covers_every_case():
    with open(fingerprints.RECORD) as f:
        recorded = json.load(f)
    assert set(recorded) == set(fingerprints.CASES)


def test_fingerprint_sees_the_last_bit():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    t = np.array([[0, 1, 2]])
    q = p.copy()
    q[2, 1] = np.nextafter(1.0, 2.0)
    assert fingerprints.fingerprint(Mesh(p, t)) != fingerprints.fingerprint(Mesh(q, t))
    assert fingerprints.fingerprint(Mesh(p, t)) != fingerprints.fingerprint(Mesh(p, t[:, [0, 2, 1]]))


@pytest.mark.parametrize("name", ["disk", "ball-seed1"])
def test_same_case_same_fingerprint(name):
    assert fingerprints.run(name)[1] == fingerprints.run(name)[1]
