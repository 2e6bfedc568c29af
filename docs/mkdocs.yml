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
nav:
  - Home: index.md
  - The cohort workflow: cohort.md
  - API reference: api/index.md
