# Print on A4 and cut by hand with scissors or a craft knife.
# Every key is optional; see docs/fabrication.md for the whole schema.
description: A4, printed, cut and scored by hand

paper:
  size: A4
  orientation: portrait
  margins: {top: 15mm, right: 10mm, bottom: 15mm, left: 10mm}

model:
  height: 150mm        # or scale: 1000 (mm per mesh unit), or size: 200mm (largest extent)
  up: y

unfold:
  strategy: optimize   # optimize (tabs in mind), 1 (longest shared edge), 2 (largest area) or best
  start: 0
  starts: 6            # start triangles tried by strategy: best
  angles: exact
  n_angles: 20
  time_budget: 30      # at most this many seconds for strategy: optimize (it stops once it stops improving)
  seed: 0

tabs:
  enabled: true
  width: 5mm
  angle: 45            # degrees between the seam and the tab's sides
  min_width: 1.5mm
  min_length: 3mm
  zigzag: false

folds:
  mountain: dash-dot
  valley: dashed
  flat: thin
  flat_angle: 5        # degrees; flatter folds are drawn thin
  score: []

labels:
  vertex: true
  edge: true
  template: true
  size: 2.5mm          # cap height
  min_size: 2mm
  template_size: 5mm
  margin: 0.4mm

layout:
  one_per_sheet: false
  gap: 3mm
  rotate: true
  page_splits: 0       # up to this many templates cut along a fold to save a sheet (0: never; see docs/fabrication.md)

outputs:
  pdf: true
  svg: true
  json: true

registration:
  marks: false
