name: channel_block
split: seen
description: U-channel with a key groove and a keyed block
units: mm
generator: scripts/make_assets.py (sketch2pose.cad.designs)
parts:
- name: channel
  mesh: channel.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -13.0]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 13.0]
  - [0.0, 0.0, 0.0, 1.0]
- name: block
  mesh: block.stl
  symmetry:
    kind: nfold
    n: 2
    axis: [0.0, 0.0, 1.0]
    origin: [0.0, 0.0, -14.5]
  pose:
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 14.5]
  - [0.0, 0.0, 0.0, 1.0]
