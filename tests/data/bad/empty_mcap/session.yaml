session: empty_mcap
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
    file: rec.mcap
    format: mcap
    channels:
      current:
        column: /supply:current
        unit: A
