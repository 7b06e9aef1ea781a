# conda / Binder environment: the same exact pins `make` installs, then cylplan itself.
name: cylplan
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements.txt
      - -e .
