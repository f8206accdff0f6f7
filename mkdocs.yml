# The documentation site: `./dev docs` (mkdocs build --strict) -> site/.
site_name: shadefit
site_description: Fitting and validation of real-time Fresnel and reflection approximations
docs_dir: docs
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started:
      - Set-up and CI: setup.md
      - Commands: commands.md
      - Python API: api.md
      - Scenes and gate files: scenes.md
  - The four results:
      - "I: Fresnel": fresnel.md
      - "II: reflections": reflect.md
      - "II: refraction": refract.md
      - "III: clustering": clustering.md
      - "IV: virtual point lights": vpl.md
      - Geometry: geometry.md
  - Checking:
      - Shader targets: targets.md
      - GPU runner and gate: gate.md
      - CI use: ci.md
      - The report: report.md
      - "The frame: three images": frame.md
  - Reference:
      - Performance: performance.md
      - Reliability: reliability.md
      - Conventions: conventions.md
      - OpenPBR and MaterialX: openpbr.md
      - Architecture and layout: architecture.md
