name: nut_bolt
split: seen
description: hex nut and a hex bolt screwed through it
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: nut
  mesh: nut.stl
  symmetry:
    kind: nfold
    n: 6
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -15.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 15.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: bolt
  mesh: bolt.stl
  symmetry:
    kind: nfold
    n: 6
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -16.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 16.0]
  - [0.0, 0.0, 0.0, 1.0]
