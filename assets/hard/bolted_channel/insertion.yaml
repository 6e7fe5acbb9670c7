# Per part: `out`, the unit direction (assembled frame) that takes it off its seat; `hover_mm`, the
# range of distances [mm] an exploded view may draw it off there ([0, 0]: always seated).
parts:
  channel:
    out: [0.0, 0.0, 1.0]
    hover_mm: [0.0, 0.0]
  plate:
    out: [0.0, 0.0, 1.0]
    hover_mm: [0.0, 0.0]
  bolt1:
    out: [0.0, 0.0, 1.0]
    hover_mm: [5.0, 15.0]
  bolt2:
    out: [0.0, 0.0, 1.0]
    hover_mm: [5.0, 15.0]
  bolt3:
    out: [0.0, 0.0, 1.0]
    hover_mm: [5.0, 15.0]
  nut1:
    out: [0.0, 0.0, -1.0]
    hover_mm: [3.0, 10.0]
  nut2:
    out: [0.0, 0.0, -1.0]
    hover_mm: [3.0, 10.0]
  nut3:
    out: [0.0, 0.0, -1.0]
    hover_mm: [3.0, 10.0]
