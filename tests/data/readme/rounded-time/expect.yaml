# read by hand from frame.csv: 7 rows, lines 2 and 8
channels:
  force: {samples: 7, unit: N, first: 77.9, last: 81.4}
  temperature: {samples: 7, unit: degC, first: 50.4, last: 50.6}
