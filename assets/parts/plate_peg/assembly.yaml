name: plate_peg
split: seen
description: plate with a through hole and a headed peg
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: plate
  mesh: plate.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -5.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 5.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: peg
  mesh: peg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -4.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 4.0]
  - [0.0, 0.0, 0.0, 1.0]
