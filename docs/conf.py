"""Sphinx configuration of aquaevo's docs site (``make docs``).

The source directory is the repository's root, read through docs/ and studies/ only, so that a
page links to a study (and a study to a page) by the same relative path on the site as in the
repository: from docs/howto/phototaxis.md, ``../../studies/phototaxis/README.md``. The build
has no network: no intersphinx, no linkcheck.
"""

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))

import aquaevo  # noqa: E402

project = "aquaevo"
author = "the aquaevo authors"
copyright = "the aquaevo authors, Apache-2.0"
release = version = aquaevo.__version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "aquaevo_reference"]
root_doc = "docs/index"
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# everything at the top but docs/ and studies/; in docs/, what is no page of the site
exclude_patterns = sorted(
    [p.name for p in ROOT.iterdir() if p.name not in ("docs", "studies")]
    + ["docs/_build", "docs/_ext", "docs/_static", "docs/README.md", "**/.ipynb_checkpoints"]
    # the pages at docs/ itself (other than the index) are not part of the site
    + [f"docs/{p.name}" for p in DOCS.glob("*.md") if p.name != "index.md"])

nitpicky = True
# types of other libraries, which no inventory resolves without the network
nitpick_ignore_regex = [(r"py:.*", r"(numpy|np|pathlib|collections\.abc|typing|mujoco|argparse)"
                                   r"(\..*)?"),
                        (r"py:class", r"(NDArray|ArrayLike|Path)")]

myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3  # page.md#a-heading links are checked like pages
smartquotes = False  # --flag stays --flag, "x" stays "x"

# the notebooks run at every build; a cell that raises fails it
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_execution_timeout = 120
nb_merge_streams = True

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_default_options = {"members": True, "undoc-members": False}

html_theme = "furo"
html_title = f"aquaevo {release}"
html_static_path = ["_static"]
html_extra_path = ["_static/root"]  # index.html at the site's root: to docs/index.html
html_css_files = ["aquaevo.css"]
html_show_sourcelink = False


def _studies_off_the_navigation(app, doctree) -> None:
    """A study's pages are reached from studies/README.md's links, not from the navigation."""
    docname = app.env.docname
    if docname.startswith("studies/") and docname != "studies/README":
        app.env.metadata[docname]["orphan"] = True


def setup(app):
    app.connect("doctree-read", _studies_off_the_navigation, priority=900)
