"""A griffe extension for the API pages (mkdocs.yml: mkdocstrings ``extensions``).

The docstrings are numpydoc, read by mkdocstrings as Markdown, but their
cross-references are Sphinx roles (``:func:`summary```, ``:class:`~ndmesh.Mesh```),
which Markdown would show as typed. They become code spans here, the text
that Sphinx would show: the last component for ``~name``, else the name. The
source files are not changed.
"""

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")


def _span(match):
    name = match.group(2)
    return f"`{name.rsplit('.', 1)[-1] if match.group(1) else name}`"


class SphinxRoles(griffe.Extension):
    def on_object(self, *, obj, **kwargs):
        if obj.docstring is not None:
            obj.docstring.value = ROLE.sub(_span, obj.docstring.value)
