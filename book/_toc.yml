format: jb-book
root: intro
parts:
  - caption: Answers first
    chapters:
      - file: findings
  - caption: The model
    chapters:
      - file: model
      - file: linear
      - file: explorer
  - caption: Reproducing the paper
    chapters:
      - file: sim1
      - file: sim2
      - file: sim3
      - file: experiments
      - file: calibration
      - file: table2
      - file: table2_appendix
  - caption: Beyond the paper
    chapters:
      - file: beyond
  - caption: Active control
    chapters:
      - file: active
      - file: own_controller
  - caption: Reading the paper
    chapters:
      - file: errata
  - caption: Reference
    chapters:
      - file: references
      - file: status
      - file: api
        sections:
          - file: api/params
          - file: api/units
          - file: api/spring
          - file: api/fractional
          - file: api/laws
          - file: api/rig
          - file: api/simulate
          - file: api/casadi_rig
          - file: api/actuators
          - file: api/linear
          - file: api/protocol
          - file: api/mechanisms
          - file: api/calibrate
          - file: api/design
          - file: api/uncertainty
          - file: api/sensitivity
          - file: api/studies
          - file: api/studies_simulations
          - file: api/studies_experiments
          - file: api/studies_table2
          - file: api/studies_selection
          - file: api/studies_readings
          - file: api/studies_claims
          - file: api/studies_friction
          - file: api/studies_findings
          - file: api/studies_explorer
          - file: api/studies_reproduce
          - file: api/studies_beyond
          - file: api/studies_active
          - file: api/studies_robust
          - file: api/plotting
          - file: api/paperdata
          - file: api/io
          - file: api/chapter
          - file: api/cli
          - file: api/commands
          - file: api/commands_params
          - file: api/commands_transmissibility
          - file: api/commands_sweep
          - file: api/commands_table2
          - file: api/commands_reproduce
          - file: api/active
          - file: api/commands_active
          - file: api/commands_floor
          - file: api/commands_chapter
          - file: api/commands_design
          - file: api/commands_export
          - file: api/commands_sensitivity
