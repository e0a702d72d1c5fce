# read by hand from logger.mat (data = 5 x 3 doubles, rig.x_mm = 1 x 5; see README.md here);
# force = 10 V + 0.12 as the manifest's scale and offset say
channels:
  force: {samples: 5, unit: N, first: 3.0, last: 3.13}
  temperature: {samples: 5, unit: degC, first: 22.5, last: 24.1}
  displacement: {samples: 5, unit: m, first: 2.0e-6, last: 8.3e-4}
