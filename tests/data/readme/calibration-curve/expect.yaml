# displacement: the raw s_mm of logger.csv through the least-squares cubic of the thesis points
# (SOURCES.md 1.1, Kalibri.m), solved apart with numpy.linalg.lstsq on raw powers
# (x = 0.00288162 s^3 - 0.10835423 s^2 + 1.85536178 s - 0.09712125, mm), then mm -> m;
# temperature read by hand
channels:
  displacement: {samples: 5, unit: m, first: 4.49813e-4, last: 1.53882e-2}
  temperature: {samples: 5, unit: degC, first: 22.5, last: 26.3}
