# The documentation site of cobotraj. Build (from the repository root):
#   mkdocs build --strict -f docs/mkdocs.yml
# Needs mkdocs, mkdocs-material and mkdocstrings[python]; the site goes to target/docs-site.
site_name: cobotraj
site_description: Certified, jerk-continuous trajectories for collaborative robots
docs_dir: pages
site_dir: ../target/docs-site

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Pipeline: pipeline.md
  - The paper: paper.md
  - Timing: timing.md
  - Certificate: certificate.md
  - Path tolerance: tolerance.md
  - Reference path: reference-path.md
  - Envelope and errors: envelope.md
  - Reliability: reliability.md
  - Real robots: robots.md
  - Command line: cli.md
  - Batch and Dask: batch.md
  - Benchmarks: benchmarks.md
  - Python API: api.md
  - "Research: timing prototype": research.md

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [../python]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: false
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: true
            filters: ["!^_", "^__call__$", "^__new__$"]

markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
