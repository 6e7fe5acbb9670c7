name: gearbox
split: multi
description: base plate, bearing housing, shaft and gear (four different parts)
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: base
  mesh: base.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -4.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 4.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: housing
  mesh: housing.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -29.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 29.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: shaft
  mesh: shaft.stl
  symmetry:
    kind: continuous
    axis: [0.0, 1.0, 0.0]
    origin: [0.0, 7.0, 0.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, -7.0]
  - [0.0, 0.0, 1.0, 32.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: gear
  mesh: gear.stl
  symmetry:
    kind: nfold
    n: 20
    axis: [0.0, 1.0, 0.0]
    origin: [0.0, -23.0, 0.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 23.0]
  - [0.0, 0.0, 1.0, 32.0]
  - [0.0, 0.0, 0.0, 1.0]
fastened: [housing, shaft]
