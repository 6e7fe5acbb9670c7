name: lbracket_bolt
split: seen
description: L-bracket and a hex bolt through its upright
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: bracket
  mesh: bracket.stl
  symmetry: {kind: none}
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 20.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: bolt
  mesh: bolt.stl
  symmetry:
    kind: nfold
    n: 6
    axis: [1.0, 0.0, 0.0]
    origin: [13.25, 0.0, 0.0]
  pose:
  - [1.0, 0.0, 0.0, -13.25]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 26.0]
  - [0.0, 0.0, 0.0, 1.0]
