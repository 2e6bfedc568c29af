site_name: bonepose
site_description: Bone poses from skin markers by global optimisation under joint constraints (Lu & O'Connor 1999)
docs_dir: pages
site_dir: ../results/site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [../src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
markdown_extensions:
  - admonition
  - tables
  - toc: {permalink: true}
  - pymdownx.superfences
hooks:
  - hooks.py
nav:
  - Home: index.md
  - The reproduction: reproduction.md
  - Beyond the paper: beyond.md
  - The peers: peers.md
  - Your own trials (CLI, marker maps): cli.md
  - Real data (OpenSim, Plug-in Gait): realdata.md
  - Conformance (Plug-in Gait on other labs' files): conformance.md
  - OpenSim models: opensim.md
  - Outputs: outputs.md
  - Recordings and the viewer: recordings.md
  - The cohort workflow: cohort.md
  - On a cluster (SLURM): cluster.md
  - Reliability: reliability.md
  - Performance: performance.md
  - Conventions: conventions.md
  - Design: design.md
  - Data and licences: data.md
  - API reference:
      - Overview and the core: api/index.md
      - Readers and writers: api/io.md
      - Calibration: api/calibration.md
      - Methods: api/methods.md
      - Gait: api/gait.md
      - A lab's trial: api/lab.md
      - CGM1 (Plug-in Gait): api/cgm1.md
      - OpenSim models: api/osim.md
      - The paper's experiment: api/experiment.md
      - Studies: api/studies.md
      - Figures and recordings: api/viz.md
      - The cohort: api/cohort.md
      - The peers: api/peers.md
