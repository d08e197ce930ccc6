title: "pneustudy: a reproducible study of a pneumatic vibration isolator"
author: pneustudy developers
copyright: "2026"
only_build_toc_files: true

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
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    mathjax_path: mathjax/tex-chtml.js
    html_static_path: ["_static"]
    html_theme_options:
      use_download_button: false
      use_repository_button: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
