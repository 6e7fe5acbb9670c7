name: pulley_axle
split: seen
description: V-groove pulley and a collared axle
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: pulley
  mesh: pulley.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -8.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 8.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: axle
  mesh: axle.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -13.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 13.0]
  - [0.0, 0.0, 0.0, 1.0]
