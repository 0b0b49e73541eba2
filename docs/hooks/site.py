"""MkDocs hooks for the ndmesh site (named in mkdocs.yml under ``hooks``).

Three things the plain docs/ folder cannot do:

1. Files that live outside docs/ are published under their own paths:
   ``CHANGELOG.md``, ``validation/REPORT.md`` with its pictures, and the
   ``benchmarks/*-results.md`` tables, so the site shows the numbers that
   the benchmark and validation commands write, not copies of them.
2. Links in docs/ pages to those files are written as they work on a
   checkout (``../validation/REPORT.md`` from ``docs/validation.md``) and
   rewritten here to the published paths, so both readers get working
   links and ``mkdocs build --strict`` still checks every one.
3. ``gallery.md`` is generated from ``examples/*.py``: each script's
   docstring, its figure (``docs/gallery/<name>.png``, made by
   ``python docs/make_gallery_figures.py``) and its code. The examples are
   not run at build time; ``tests/test_examples.py`` runs them.
"""

import ast
import pathlib
import posixpath
import re

from mkdocs.structure.files import File

ROOT = pathlib.Path(__file__).resolve().parents[2]
DOCS = "docs"
MOUNTED = ["CHANGELOG.md", "validation/REPORT.md", "validation/*.png", "benchmarks/*-results.md"]
LINK = re.compile(r"(\]\()([^)\s#]+)([^)]*\))")

_mounted = set()


def on_files(files, config):
    for pattern in MOUNTED:
        for path in sorted(ROOT.glob(pattern)):
            uri = path.relative_to(ROOT).as_posix()
            _mounted.add(uri)
            files.append(File(uri, str(ROOT), config["site_dir"], config["use_directory_urls"]))
    files.append(File.generated(config, "gallery.md", content=gallery_markdown()))
    return files


def on_page_markdown(markdown, page, config, files):
    here = posixpath.dirname(page.file.src_uri)
    if page.file.src_uri in _mounted:
        return markdown

    def rewrite(match):
        target = match.group(2)
        if "://" in target or target.startswith(("/", "mailto:")):
            return match.group(0)
        in_repo = posixpath.normpath(posixpath.join(DOCS, here, target))
        if in_repo in _mounted:
            target = posixpath.relpath(in_repo, here or ".")
        return match.group(1) + target + match.group(3)

    return LINK.sub(rewrite, markdown)


def _figure(stem, source):
    """The example's picture: docs/gallery/<stem>.png, else a PNG it writes that docs/ holds."""
    if (ROOT / DOCS / "gallery" / f"{stem}.png").exists():
        return f"gallery/{stem}.png"
    for name in re.findall(r"[\"']([\w-]+\.png)[\"']", source):
        if (ROOT / DOCS / name).exists():
            return name
    return None


def gallery_markdown():
    lines = [
        "# Gallery",
        "",
        "Every script in `examples/` runs as it is, from any folder, and writes its mesh",
        "there (`python examples/disk.py` writes `disk.vtu`); `tests/test_examples.py` runs",
        "each one. The pictures are made by `python docs/make_gallery_figures.py` (the",
        "`viz` extra): 2-D meshes drawn whole, 3-D meshes clipped and coloured by radius",
        "ratio, 4-D meshes as slices at fixed last coordinate (see [Slices](slices.md)).",
        "",
    ]
    scripts = sorted((ROOT / "examples").glob("*.py"))
    for dim in ("2-D", "3-D", "4-D"):
        lines += [f"## {dim}", ""]
        for path in scripts:
            if _dimension(path.stem) == dim:
                lines += _entry(path)
    return "\n".join(lines)


def _dimension(stem):
    return {"_3d": "3-D", "_4d": "4-D"}.get(stem[-3:], "2-D")


def _entry(path):
    source = path.read_text(encoding="utf-8")
    module = ast.parse(source)
    doc = ast.get_docstring(module)
    title, _, rest = (doc or path.stem).partition("\n")
    title = title.rstrip(".")
    start = module.body[0].end_lineno if doc else 0
    code = "\n".join(source.splitlines()[start:])
    lines = [f"### {title}", ""]
    figure = _figure(path.stem, source)
    if figure:
        lines += [f"![{title}]({figure})", ""]
    if rest.strip():
        lines += [rest.strip(), ""]
    return lines + [f'```python title="examples/{path.name}"', code.strip(), "```", ""]
