# The documentation site: `.venv/bin/mkdocs build --strict` (writes site/) or `.venv/bin/mkdocs serve`.
site_name: softjax
site_description: Differentiable analytical models and gradient-based design of pneumatic soft actuators, in JAX.
docs_dir: docs
theme:
  name: readthedocs
markdown_extensions:
  - tables
  - toc:
      permalink: true
# --strict turns every warning into an error: broken links between pages, missing anchors, pages
# left out of the nav
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Command line: cli.md
  - Files: files.md
  - Physics: physics.md
  - Performance: performance.md
  - Development: development.md
