# read by hand from test.xlsx (sheet "test 1"): data rows 6, 7 and 9; B in kN, C in %, I unnamed
channels:
  force: {samples: 3, unit: N, first: 30.5, last: 33.5}
  strain: {samples: 3, unit: "1", first: 0.01, last: 0.02}
  current: {samples: 3, unit: A, first: 2.08, last: 0.0}
