session: unreadable_video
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
  cam:
    file: top.mp4
    format: video
    markers: shapes
