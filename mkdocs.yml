# The documentation site: `pip install ".[docs]" && mkdocs build --strict`
# (tests/test_docs.py builds it in CI; `mkdocs serve` previews it).
site_name: ndmesh
site_description: DistMesh-style simplex meshes in 2-D, 3-D and 4-D
docs_dir: docs
strict: true
# Every link and anchor is checked: a broken one fails the strict build.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    scheme: default

# Python in docs/ (figure scripts, these hooks) is not part of the site.
exclude_docs: |
  *.py
  hooks/
  quality-ball.json
  quality-ball.txt

hooks:
  - docs/hooks/site.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            extensions:
              - docs/hooks/griffe_rst.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: false
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2

nav:
  - Home: index.md
  - User guide:
      - Geometry: geometry.md
      - Sizing: sizing.md
      - Surface files: surfaces.md
      - Quality and validity: quality.md
      - 4-D meshes: 4d.md
      - Slices of 4-D meshes: slices.md
      - Boundary groups: boundary-groups.md
      - The command line: cli.md
  - Gallery: gallery.md
  - API reference:
      - generate, Mesh, Settings: api/index.md
      - Geometry: api/geometry.md
      - Sizing: api/sizing.md
      - Quality: api/quality.md
      - Files: api/io.md
      - Tags, checks, slices: api/tools.md
      - Errors: api/errors.md
  - Design notes:
      - Architecture: architecture.md
      - The engine: engine.md
      - The final triangulation: final-triangulation.md
      - Sliver removal: slivers.md
      - Performance: performance.md
  - Results:
      - Validation: validation.md
      - Validation report: validation/REPORT.md
      - Benchmarks: benchmarks.md
      - Benchmark tables:
          - Sliver removal: benchmarks/quality-results.md
          - Robustness: benchmarks/robustness-results.md
          - Speed: benchmarks/speed-results.md
          - 4-D trade-off: benchmarks/tradeoff_4d-results.md
          - Shape families: benchmarks/families-results.md
          - Surface files: benchmarks/surfaces-results.md
          - Validity tolerances: benchmarks/validity_tolerances-results.md
      - Shape families: families.md
      - 2-D meshes: planar.md
  - Changelog: CHANGELOG.md
