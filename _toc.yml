format: jb-book
root: book/intro
chapters:
  - file: book/01_dynamics
  - file: book/03_lqr_synthesis
  - file: book/04_time_responses
  - file: book/05_singular_values
