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
    - balloonlqr.book.sphinx_tables
    - balloonlqr.book.sphinx_explore
    # The API reference (book/api.md): one page per module, generated at build time into
    # book/_generated/ (git-ignored), each object linked to its highlighted source.
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.napoleon
    - sphinx.ext.viewcode
    - balloonlqr.book.sphinx_api
    # Names in the chapters' code cells linked to their entries in the API reference.
    - sphinx_codeautolink
  config:
    # sphinx-codeautolink: each name a code cell calls links to its API page.  Offline there are
    # no inventories of other projects (NumPy, SciPy, python-control), and the chapters' own
    # modules are left out of the reference by design, so names that resolve nowhere are not
    # warned of; doctest flags stay in the examples, which codeautolink matches to the HTML.
    codeautolink_concat_default: true
    codeautolink_warn_on_missing_inventory: false
    codeautolink_warn_on_failed_resolve: false
    trim_doctest_flags: false
    # No network at build or reading time: no intersphinx, MathJax bundled.
    intersphinx_mapping: {}
    nb_merge_streams: true
    nb_render_markdown_format: myst
    html_show_copyright: true
    html_last_updated_fmt: ""
    suppress_warnings: []
    # API reference.  The docstrings are numpydoc; their types ("ndarray", "array_like",
    # "control.StateSpace", "sequence of float") are prose for the reader, so napoleon keeps them
    # as text instead of making cross-references that nothing offline can resolve.  Signatures
    # are shown without their annotations for the same reason; the docstrings give the types.
    templates_path: ["_templates"]
    autosummary_generate: true
    autosummary_imported_members: false
    autodoc_member_order: bysource
    autodoc_typehints: none
    add_module_names: false
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_use_ivar: true
    napoleon_preprocess_types: false
    # "Attributes" read like "Parameters": a field list, not attribute directives whose
    # ":type:" would again be cross-referenced.
    napoleon_custom_sections: [["Attributes", "params_style"]]
    # Nitpicky builds (-n) resolve every cross-reference.  Offline there is no intersphinx, so the
    # docstrings' references to NumPy, SciPy and python-control cannot resolve; nor can those
    # to the parts of balloonlqr the reference leaves out by design (the chapters, the book's
    # formatting, the CLI) or to private helpers (their source is one "[source]" link away).
    nitpick_ignore_regex:
      - ['py:.*', '(numpy|scipy|control)(\..+)?']
      - ['py:.*', 'balloonlqr\.(chapters|book|cli)(\..+)?']
      - ['py:.*', '(.+\.)?_[^.]+']
