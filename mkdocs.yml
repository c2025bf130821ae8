site_name: jaxbc
site_description: >-
  Johnson-Jackson wall boundary conditions for granular flows in JAX, with the specularity
  coefficient derived from particle-wall collision physics (Li & Benyahia, AIChE J. 2012).
copyright: Copyright (c) 2026, the jaxbc developers (BSD-3-Clause)
docs_dir: docs
exclude_docs: |
  /_ext/
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

nav:
  - Getting started: index.md
  - The model: model.md
  - Choosing a method: methods.md
  - Wall models: wall_models.md
  - Export to CFD codes: export.md
  - The Couette solver: solvers.md
  - The riser solver: riser.md
  - The duct solver: duct.md
  - Sharded evaluation: sharding.md
  - The paper's claims: claims.md
  - Domains and edge values: domain.md
  - Notebooks:
      - The wall conditions in your own solver: notebooks/own_solver.ipynb
      - Collision laws: notebooks/collision_laws.ipynb
      - Effective specularity: notebooks/effective_specularity.ipynb
      - Stress ratio: notebooks/stress_ratio.ipynb
      - Refitting Eq. 44: notebooks/refit.ipynb
      - Speed versus error: notebooks/speed_vs_error.ipynb
      - Couette flow: notebooks/couette.ipynb
      - Riser flow: notebooks/riser.ipynb
  - API reference:
      - jaxbc: api/index.md
      - jaxbc.collision: api/collision.md
      - jaxbc.methods: api/methods.md
      - jaxbc.exact: api/exact.md
      - jaxbc.correlations: api/correlations.md
      - jaxbc.quadrature: api/quadrature.md
      - jaxbc.surrogate: api/surrogate.md
      - jaxbc.special: api/special.md
      - jaxbc.boundary: api/boundary.md
      - jaxbc.fit: api/fit.md
      - jaxbc.export: api/export.md
      - jaxbc.couette: api/couette.md
      - jaxbc.riser: api/riser.md
      - jaxbc.duct: api/duct.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

# MathJax is served by the site itself (docs/_ext/mathjax_local.py copies it from the pinned
# django-static-mathjax package): formulas render offline, nothing is fetched from a CDN.
hooks:
  - docs/_ext/mathjax_local.py

extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-mml-chtml.js

plugins:
  - search
  - mkdocs-jupyter:
      # the notebooks are committed executed (scripts/execute_notebooks.py) and shown with their
      # outputs and figures; tests/test_notebooks.py checks the outputs match a fresh run
      execute: false
      include_source: true
      cache: false          # no .cache/ in the checkout; converting 6 notebooks takes ~1 s
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles   # Sphinx roles -> cross-references
            docstring_options:
              # pytree classes document their fields as constructor parameters
              warn_unknown_params: false
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_submodules: false
            show_if_no_docstring: true
            # a constant's value is code of the implementation (`('auto', *_ALIASES)`,
            # `_pytree(...)`): its docstring says what it holds
            show_attribute_values: false
            members_order: source
            filters: ["!^_"]
            separate_signature: true
            show_signature_annotations: true
            merge_init_into_class: true
            docstring_section_style: table
