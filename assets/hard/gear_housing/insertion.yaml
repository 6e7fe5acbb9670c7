# Per part: `out`, the unit direction (assembled frame) that takes it off its seat; `hover_mm`, the
# range of distances [mm] an exploded view may draw it off there ([0, 0]: always seated).
parts:
  housing:
    out: [0.0, 0.0, 1.0]
    hover_mm: [0.0, 0.0]
  gear_base:
    out: [0.0, 0.0, 1.0]
    hover_mm: [0.0, 0.0]
  gear:
    out: [0.0, 0.0, 1.0]
    hover_mm: [4.0, 15.0]
  cover:
    out: [0.0, 0.0, 1.0]
    hover_mm: [8.0, 20.0]
  bearing_a:
    out: [0.0, -1.0, 0.0]
    hover_mm: [2.0, 5.0]
  bearing_b:
    out: [0.0, 1.0, 0.0]
    hover_mm: [2.0, 5.0]
  shaft:
    out: [0.0, 1.0, 0.0]
    hover_mm: [8.0, 20.0]
  pulley:
    out: [0.0, -1.0, 0.0]
    hover_mm: [5.0, 15.0]
  collar:
    out: [0.0, 1.0, 0.0]
    hover_mm: [4.0, 12.0]
