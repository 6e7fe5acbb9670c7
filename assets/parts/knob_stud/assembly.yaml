name: knob_stud
split: unseen
description: five-lobed knob on a collared stud
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: knob
  mesh: knob.stl
  symmetry:
    kind: nfold
    n: 5
    axis: [0.0, 0.0, 1.0]
    origin: [-1.710122108, 0.0, -10.0]
  pose:
  - [1.0, 0.0, 0.0, 1.710122108]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 10.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: stud
  mesh: stud.stl
  symmetry:
    kind: nfold
    n: 6
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, 0.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
