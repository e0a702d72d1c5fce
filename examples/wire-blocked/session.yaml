session: wire-blocked
device: sma_wire
description: Flexinol-like 0.010 in wire held by a load cell (blocked), 2 N preload,
  650 mA for 8 s
ambient_c: 23.0
geometry:
  wire:
    diameter_m: 0.000254
    length_m: 0.1
  load:
    kind: blocked
    preload_n: 2.0
protocol:
  kind: current
  unit: A
  steps:
  - - 0.0
    - 0.0
  - - 1.0
    - 0.65
  - - 9.0
    - 0.0
sensors:
  logger:
    file: loadcell.tsv
    format: tsv
    time:
      column: time_ms
      unit: ms
    channels:
      force:
        column: F_V
        unit: V
        scale: 10.0
        offset: 0.12
      temperature:
        column: T_C
        unit: degC
