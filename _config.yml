# Jupyter Book 1 configuration for the balloonlqr study.
# Papermill executes the notebooks (balloonlqr book); the book only renders them.
title: "balloonlqr: LQR pointing control of a balloon payload, reproduced"
author: balloonlqr developers
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [".venv/*", ".lockvenv/*", "_build/*", "notebooks/*", "runs/*", "tests/*", "benchmarks/*", "browser_tests/*", ".pytest_cache/*", ".git/*", ".ci/*", "README.md", "**/.ipynb_checkpoints", "book/.*"]

execute:
  execute_notebooks: "off"

bibtex_bibfiles:
  - book/references.bib

parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true

sphinx:
  extra_extensions:
    - sphinx-mathjax-offline
    - balloonlqr.book.sphinx_offline
    - balloonlqr.book.sphinx_explore
  config:
    # No network at build or reading time: no intersphinx, MathJax bundled.
    intersphinx_mapping: {}
    nb_merge_streams: true
    nb_render_markdown_format: myst
    html_show_copyright: true
    html_last_updated_fmt: ""
    suppress_warnings: []
