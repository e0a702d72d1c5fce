# read by hand from logger.csv; force = 10 V + 0.12 as the manifest's scale and offset say
channels:
  displacement: {samples: 5, unit: m, first: 2.0e-6, last: 8.33e-4}
  temperature: {samples: 5, unit: degC, first: 22.5, last: 26.1}
  force: {samples: 5, unit: N, first: 3.0, last: 3.59}
