session: xlsx_not_a_workbook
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
    file: notes.xlsx
    format: xlsx
    time:
      column: Time (s)
      unit: s
    channels:
      force:
        column: Load (N)
        unit: N
