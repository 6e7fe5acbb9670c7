name: table
split: multi
description: table top and four legs (Algorithm 1, five steps)
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: top
  mesh: top.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -53.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 53.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leg1
  mesh: leg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -27.0]
  pose:
  - [1.0, 0.0, 0.0, -35.0]
  - [0.0, 1.0, 0.0, -20.0]
  - [0.0, 0.0, 1.0, 27.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leg2
  mesh: leg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -27.0]
  pose:
  - [1.0, 0.0, 0.0, 35.0]
  - [0.0, 1.0, 0.0, -20.0]
  - [0.0, 0.0, 1.0, 27.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leg3
  mesh: leg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -27.0]
  pose:
  - [1.0, 0.0, 0.0, 35.0]
  - [0.0, 1.0, 0.0, 20.0]
  - [0.0, 0.0, 1.0, 27.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: leg4
  mesh: leg.stl
  symmetry:
    kind: continuous
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -27.0]
  pose:
  - [1.0, 0.0, 0.0, -35.0]
  - [0.0, 1.0, 0.0, 20.0]
  - [0.0, 0.0, 1.0, 27.0]
  - [0.0, 0.0, 0.0, 1.0]
