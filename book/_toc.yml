format: jb-book
root: intro
parts:
  - caption: The model
    chapters:
      - file: model
      - file: linear
  - caption: Reproducing the paper
    chapters:
      - file: sim1
      - file: sim2
      - file: sim3
      - file: experiments
  - caption: Reading the paper
    chapters:
      - file: errata
