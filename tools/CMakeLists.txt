# paxsense: the analysis CLI, a thin main plus one file per subcommand.
add_executable(paxsense
  main.cpp
  cli.cpp
  simulate.cpp
  psd.cpp
  rides.cpp
  summarize.cpp
  modes.cpp
  model.cpp
  estimate.cpp
  figures.cpp
  calibrate.cpp
  ride_summaries.cpp
  svg_plot.cpp
)
target_link_libraries(paxsense PRIVATE paxsense_common)
