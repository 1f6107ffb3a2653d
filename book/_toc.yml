# Table of contents (sphinx-external-toc), paths relative to the repository root.
format: jb-book
root: book/intro
parts:
  - caption: Chapters
    numbered: true
    chapters:
      - file: notebooks/01_system_description
      - file: notebooks/02_experimental_data
      - file: notebooks/03_fir_identification
      - file: notebooks/04_parametric_fitting
      - file: notebooks/05_experiment_design
      - file: notebooks/06_perturbators
      - file: notebooks/07_speed_dependence
      - file: notebooks/08_which_method
      - file: notebooks/09_model_adequacy
  - caption: Using the method
    chapters:
      - file: notebooks/identify_your_runs
      - file: notebooks/your_bicycle
      - file: notebooks/bicycle_uncertainty
  - caption: Appendices
    chapters:
      - file: notebooks/a_lunteren_stassen
      - file: notebooks/b_input_signals
      - file: notebooks/c_double_pendulum
      - file: notebooks/d_covariance
      - file: notebooks/e_sensors
      - file: notebooks/errata
  - caption: Reference
    chapters:
      - file: book/api
      - file: book/bibliography
