# Per part: `out`, the unit direction (assembled frame) that takes it off its seat; `hover_mm`, the
# range of distances [mm] an exploded view may draw it off there ([0, 0]: always seated).
parts:
  board:
    out: [0.0, 0.0, 1.0]
    hover_mm: [0.0, 0.0]
  round_hole_8mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [4.0, 12.0]
  round_hole_12mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [4.0, 12.0]
  round_hole_16mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [4.0, 12.0]
  rectangular_hole_12mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [4.0, 12.0]
  round_peg_8mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [6.0, 20.0]
  round_peg_12mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [6.0, 20.0]
  round_peg_16mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [6.0, 20.0]
  rectangular_peg_12mm:
    out: [0.0, 0.0, 1.0]
    hover_mm: [6.0, 20.0]
