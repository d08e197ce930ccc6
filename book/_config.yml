title: "pneustudy: a reproducible study of a pneumatic vibration isolator"
author: pneustudy developers
copyright: "2026"
only_build_toc_files: true

# the bibliography (book/references.md): sphinxcontrib-bibtex
bibtex_bibfiles:
  - references.bib

execute:
  execute_notebooks: cache
  allow_errors: false
  timeout: 600
  stderr_output: show

parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist

html:
  use_issues_button: false
  use_repository_button: false
  use_edit_page_button: false

sphinx:
  extra_extensions:
    - sphinx.ext.autodoc
    - numpydoc
  local_extensions:
    pneustudy_apidoc: _ext
    pneustudy_plotly: _ext
    pneustudy_assets: _ext     # each page loads each script once (no THEBE_JS_URL redeclared)
  config:
    # API reference (book/api.md): autodoc + numpydoc, offline (no intersphinx)
    autodoc_typehints: none
    autodoc_member_order: bysource
    autodoc_default_options: {members: true, ignore-module-all: true}
    numpydoc_show_class_members: false
    numpydoc_class_members_toctree: false
    numpydoc_xref_param_type: false
    # -n: references to external types cannot resolve without intersphinx
    nitpick_ignore_regex:
      - ["py:.*", "(numpy|np|pandas|pd|scipy|control|ct|casadi|ca|matplotlib|plt|numba|typing|argparse|pathlib|os|collections|concurrent|dataclasses)(\\..*)?"]
      # private modules are not in the reference
      - ["py:.*", "pneustudy\\._.*"]
      - ["py:.*", "(ArrayLike|NDArray|Path|Mapping|Sequence|Iterable|Callable|Any|Optional|Union|DataFrame|Series|ndarray|Figure|Axes)"]
    # text/markdown outputs (display(Markdown(...))) parsed as MyST, so their $...$ math renders
    nb_render_markdown_format: myst
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    mathjax_path: mathjax/tex-chtml.js
    html_static_path: ["_mathjax_static", "_css"]  # copied to _static/; not book/_static, whose every .js Jupyter Book loads on each page
    html_css_files: ["pneustudy.css"]
    bibtex_reference_style: author_year
    html_theme_options:
      # every chapter offers its source notebook (MyST .md, opens in JupyterLab with jupytext)
      # and a print-to-PDF; both are files of the built site, so the button works offline
      use_download_button: true
      use_repository_button: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
