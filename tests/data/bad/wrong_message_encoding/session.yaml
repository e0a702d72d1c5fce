session: wrong_message_encoding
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
    file: ../../external/ros2_rosbag2/rosbag2_tests/resources/mcap/wrong_rmw_test/wrong_rmw_test_0.mcap
    format: mcap
    channels:
      current:
        column: /test_topic:int32_value
        unit: A
