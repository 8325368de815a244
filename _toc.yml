format: jb-book
root: book/intro
chapters:
  - file: book/03_lqr_synthesis
  - file: book/05_singular_values
