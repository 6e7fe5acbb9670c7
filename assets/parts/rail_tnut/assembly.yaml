name: rail_tnut
split: unseen
description: T-slot rail with a T-nut slid into its slot
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: rail
  mesh: rail.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -15.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 15.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: tnut
  mesh: tnut.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -23.800000191]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 23.800000191]
  - [0.0, 0.0, 0.0, 1.0]
