site_name: infogather-bench
site_description: A benchmark harness for adaptive information gathering
docs_dir: docs
site_dir: site
theme: readthedocs
strict: true
nav:
  - Home: index.md
  - Running suites: running.md
  - Suite files: suites.md
  - Worlds: worlds.md
  - Recorded data: recorded.md
  - Policies and learners: policies.md
  - The belief: belief.md
  - Isolation: isolation.md
  - Results and statistics: results.md
  - Writing plug-ins: plugins.md
  - Reference results: reference-results.md
  - Performance: performance.md
  - Design: design.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            docstring_style: google
            show_root_heading: false
            heading_level: 3
validation:
  nav:
    omitted_files: ignore
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
