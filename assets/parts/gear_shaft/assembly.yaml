name: gear_shaft
split: seen
description: spur gear with a keyway and a keyed shaft
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: gear
  mesh: gear.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 6.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: shaft
  mesh: shaft.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 1.350000143]
  - [0.0, 0.0, 1.0, 6.0]
  - [0.0, 0.0, 0.0, 1.0]
