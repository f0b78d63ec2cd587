# The documentation site: `.venv/bin/pip install -e ".[docs]"`, then `.venv/bin/mkdocs build --strict`
# (writes site/) or `.venv/bin/mkdocs serve`. Pages: docs/*.md; the API reference (docs/api/) is
# generated from the numpydoc docstrings by mkdocstrings; the notebooks are notebooks/*.ipynb, added
# by docs/hooks.py and rendered by mkdocs-jupyter without executing them (CI runs them with nbmake).
site_name: softjax
site_description: Differentiable analytical models and gradient-based design of pneumatic soft actuators, in JAX.
docs_dir: docs
# docs/hooks.py is build code, not a page or a file of the site
exclude_docs: |
  /hooks.py
hooks:
  - docs/hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - navigation.indexes
    - toc.follow
    - search.highlight
    - search.suggest
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: light mode
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.details
  # $...$ and $$...$$ in physics.md (and the notebooks) are kept as TeX for MathJax, not read as Markdown
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocs-jupyter:
      # only the notebooks docs/hooks.py adds (a .py or .md under docs/ is never taken for one)
      include: ["*.ipynb"]
      execute: false
      include_source: true
      # no .cache/ left in the checkout; converting the five notebooks takes a few seconds
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            # reST roles as links, jit-wrapped functions with their signatures, ... (docs/hooks.py)
            extensions:
              - docs/hooks.py:SoftjaxDocs
            filters: public          # a package's __all__; elsewhere every name without a leading _
            members_order: [__all__, source]   # a package's members in the order of its __all__
            group_by_category: false
            show_source: false
            show_root_heading: true     # the page's title: the package (or module), with its anchor
            heading_level: 1
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            line_length: 100
            merge_init_into_class: true
            show_if_no_docstring: true
            docstring_section_style: table
            show_bases: true
            summary: false
            show_labels: false
# --strict turns every warning into an error: broken links between pages, missing anchors, pages
# left out of the nav, and every warning griffe gives while it reads the docstrings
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
  - Notebooks:
      - notebooks/01_fibre_tube.ipynb
      - notebooks/02_bending_tube.ipynb
      - notebooks/03_textile_actuator.ipynb
      - notebooks/04_finger_and_thumb_design.ipynb
      - notebooks/05_glove.ipynb
  - API reference:
      - api/index.md
      - softjax.tube: api/tube.md
      - softjax.bending: api/bending.md
      - softjax.textile: api/textile.md
      - softjax.core: api/core.md
      - softjax.materials: api/materials.md
      - softjax.maps: api/maps.md
      - softjax.actuator: api/actuator.md
      - softjax.glove: api/glove.md
      - softjax.crawler: api/crawler.md
      - softjax.motion: api/motion.md
