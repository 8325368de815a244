format: jb-book
root: book/intro
chapters:
  - file: book/03_lqr_synthesis
