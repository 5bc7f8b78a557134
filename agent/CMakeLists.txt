# paxsense_agent: sample sources, the on-car pipeline, spool and uploader.
add_library(paxsense_agent STATIC
  config.cpp
  imu/source.cpp
  imu/simulator_source.cpp
  imu/replay_source.cpp
  imu/i2c_bus.cpp
  imu/lsm9ds1.cpp
  imu/lsm9ds1_source.cpp
  imu/iio_source.cpp
  spool.cpp
  uploader.cpp
  health.cpp
  raw_recorder.cpp
  agent.cpp
)
target_link_libraries(paxsense_agent PUBLIC paxsense_common paxsense_daemon PRIVATE paxsense_net)

add_executable(paxsense-agent main.cpp)
target_link_libraries(paxsense-agent PRIVATE paxsense_agent)
