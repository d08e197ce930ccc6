format: jb-book
root: intro
parts:
  - caption: The model
    chapters:
      - file: model
      - file: linear
  - caption: Reading the paper
    chapters:
      - file: errata
