# The documentation site: the pages of docs/ and an API reference built from the docstrings (docs/api/).
#   pip install -e ".[docs]"; mkdocs serve      (or: mkdocs build --strict -d site)
# tests/test_api_docs.py builds it with --strict: every warning (a broken link, a docstring griffe cannot
# read, an object that does not resolve) fails the suite.
site_name: spr3pin
site_description: Compliance and stiffness of parallel kinematic machines with gravity, on Pinocchio
repo_url: https://github.com/spr3pin/spr3pin
# the default mkdocs theme: no extra dependency (mkdocs-material is not needed for an API reference)
theme: readthedocs
docs_dir: docs
# the numbers files and the example data of docs/ are not pages
exclude_docs: |
  *.txt
  identify_example/
validation:
  # links to files outside docs/ (../spr3pin/..., ../examples/...) are what the pages of the repository
  # name on GitHub; in the site they are not pages: reported as info, not as warnings
  links:
    not_found: info
    unrecognized_links: info
  omitted_files: info
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            # The docstrings are prose with reStructuredText literals (``x``) and "Args"-free parameter
            # descriptions, the paper's equations named in the text, not one docstring convention's sections.
            # docstring_style: null renders each docstring as written (Markdown) and asks griffe for no
            # section parsing, so no warning about a section a docstring never meant to have; the
            # signatures with their type hints carry the parameters.
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            # the public API: names without a leading underscore (and __all__ where a module has one)
            filters: ["!^_"]
            show_submodules: false
nav:
  - Home: design.md
  - Machines: machines.md
  - Compliance: compliance.md
  - Compliance tables: compliance_tables.md
  - Machines tables: machines_tables.md
  - Stewart tables: machines_stewart_tables.md
  - Modes: modes.md
  - Identify: identify.md
  - Studies: studies.md
  - Workspace: workspace.md
  - Limits: limits.md
  - URDF: urdf.md
  - Viz: viz.md
  - Finite elements: fe.md
  - Cluster: cluster.md
  - Startup: startup.md
  - Mutation testing: mutation.md
  - API reference:
      - spr3pin: api/spr3pin.md
      - closedloop: api/closedloop.md
      - paper: api/paper.md
      - registry: api/registry.md
      - studies: api/studies.md
