# read by hand from logger.txt: rows 1..7 without row 3 (a repeat of row 2) are 0..500 ms;
# the window keeps 0.1..0.4 s (rows 2, 4, 5, 6)
channels:
  temperature: {samples: 4, unit: degC, first: 22.6, last: 25.3}
  displacement: {samples: 4, unit: m, first: 1.0e-5, last: 6.1e-4}
