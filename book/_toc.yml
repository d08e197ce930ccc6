format: jb-book
root: intro
parts:
  - caption: The model
    chapters:
      - file: model
  - caption: Reading the paper
    chapters:
      - file: errata
