name: tabletop_leg
split: seen
description: a square table top and one leg in its socket
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: top
  mesh: top.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 53.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leg
  mesh: leg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -27.0]
  pose:
  - [1.0, 0.0, 0.0, 18.0]
  - [0.0, 1.0, 0.0, 18.0]
  - [0.0, 0.0, 1.0, 27.0]
  - [0.0, 0.0, 0.0, 1.0]
