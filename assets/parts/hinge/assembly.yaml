name: hinge
split: seen
description: two hinge leaves with interleaved knuckles
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: leaf_a
  mesh: leaf_a.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 12.5]
  - [0.0, 0.0, 1.0, 5.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leaf_b
  mesh: leaf_b.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, -12.5]
  - [0.0, 0.0, 1.0, 5.0]
  - [0.0, 0.0, 0.0, 1.0]
