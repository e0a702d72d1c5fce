session: wire-bias-spring
device: sma_wire
description: 'Flexinol-like 0.010 in wire on a 1 N/mm bias spring, 680 mA: a full
  cycle (1-9 s), then a 4 s pulse that stops half way through the transformation (a
  minor loop)'
ambient_c: 23.0
geometry:
  wire:
    diameter_m: 0.000254
    length_m: 0.1
  load:
    kind: bias_spring
    stiffness_n_per_m: 1000.0
    preload_n: 3.0
protocol:
  kind: current
  unit: A
  steps:
  - - 0.0
    - 0.0
  - - 1.0
    - 0.68
  - - 9.0
    - 0.0
  - - 17.0
    - 0.68
  - - 21.0
    - 0.0
sensors:
  logger:
    file: logger.csv
    format: csv
    time:
      column: t_s
      unit: s
    channels:
      displacement:
        column: x_mm
        unit: mm
      temperature:
        column: T_C
        unit: degC
      current:
        column: I_A
        unit: A
