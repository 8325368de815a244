format: jb-book
root: book/intro
parts:
  - caption: Summary
    chapters:
      - file: book/00_summary
  - caption: The paper, section by section
    chapters:
      - file: book/01_dynamics
      - file: book/02_state_spaces
      - file: book/03_lqr_synthesis
      - file: book/04_singular_values
      - file: book/05_time_responses
  - caption: Beyond the paper
    chapters:
      - file: book/06_pointing_accuracy
      - file: book/07_monte_carlo
      - file: book/08_pointing_design
  - caption: Explore
    chapters:
      - file: book/09_explore
  - caption: Reference
    chapters:
      - file: book/10_errata
      - file: book/11_reproducing
      - file: book/api
      - file: book/glossary
      - file: book/references
