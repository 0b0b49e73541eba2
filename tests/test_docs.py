"""The documentation site builds with every warning an error (mkdocs.yml, docs/, the docstrings)."""

import importlib.util
import pathlib
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).parent.parent
# mkdocs, mkdocs-material and mkdocstrings-python: the docs extra
MISSING = [m for m in ("mkdocs", "material", "mkdocstrings_handlers") if importlib.util.find_spec(m) is None]


@pytest.mark.skipif(bool(MISSING), reason="the docs site needs the docs extra: pip install '.[docs]'")
def test_site_builds_strict(tmp_path):
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )
    seconds = time.perf_counter() - start
    assert run.returncode == 0, run.stderr[-4000:]
    site = tmp_path / "site"
    for page in ("index.html", "gallery/index.html", "api/index.html", "validation/REPORT/index.html"):
        assert (site / page).exists(), page
    assert "ndmesh.pipeline.generate" in (site / "api" / "index.html").read_text(encoding="utf-8")
    assert seconds < 60, f"the docs build took {seconds:.0f} s"
