session: unit_mismatch
device: sma_wire
ambient_c: 23.0
protocol:
  kind: current
  unit: A
  steps:
  - - 0.0
    - 0.0
  - - 1.0
    - 0.45
sensors:
  logger:
    file: mts.txt
    format: mts
    time:
      column: Time (s)
      unit: s
    channels:
      force:
        column: Load (kN)
        unit: N
