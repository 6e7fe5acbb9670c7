name: housing_bushing
split: seen
description: pillow-block housing and a flanged bushing
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: housing
  mesh: housing.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -22.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 22.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: bushing
  mesh: bushing.stl
  symmetry:
    kind: continuous
    axis: [0.0, 1.0, 0.0]
    origin: [0.0, -1.5, 0.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 1.5]
  - [0.0, 0.0, 1.0, 26.0]
  - [0.0, 0.0, 0.0, 1.0]
