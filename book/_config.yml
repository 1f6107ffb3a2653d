# Jupyter Book 1.x configuration for bikeid.
# Built from the repository root (see Makefile):
#   jupyter-book build . --config book/_config.yml --toc book/_toc.yml
title: "bikeid: rider control identification in bicycling, re-derived"
author: the bikeid developers
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - .venv
  - .git
  - _nb
  - book/_build
  - data
  - tests
  - scripts
  - results
  - README.md
  - "**/.ipynb_checkpoints"
  - "notebooks/*.ipynb"

execute:
  # The cache only looks at cell text and misses changes in bikeid_core: always execute.
  execute_notebooks: force
  timeout: 600
  allow_errors: false
  stderr_output: show
  run_in_temp: false

bibtex_bibfiles:
  - book/references.bib

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution
    - linkify

html:
  use_issues_button: false
  use_repository_button: false
  use_edit_page_button: false
  use_download_button: false
  use_multitoc_numbering: true

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  colab_url: ""
  thebe: false

latex:
  latex_documents:
    targetname: bikeid.tex

sphinx:
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
    - sphinx.ext.mathjax
    - sphinx-mathjax-offline
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    bibtex_reference_style: author_year
    suppress_warnings: ["mystnb.unknown_mime_type"]
    autodoc_member_order: bysource
    autodoc_typehints: none
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_rtype: false
    html_show_copyright: true
    mathjax_path: mathjax/tex-chtml.js
