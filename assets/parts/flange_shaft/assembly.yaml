name: flange_shaft
split: seen
description: bolted flange with a hub and a stepped shaft
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: flange
  mesh: flange.stl
  symmetry:
    kind: nfold
    n: 4
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -10.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 10.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: shaft
  mesh: shaft.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -17.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 17.0]
  - [0.0, 0.0, 0.0, 1.0]
