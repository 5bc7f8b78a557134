# Benchmarks print figures and assert nothing; run them by hand (see docs/performance.md).
add_executable(welch_bench welch_bench.cpp)
target_link_libraries(welch_bench PRIVATE paxsense_common)
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE paxsense_common)
add_executable(estimator_accuracy estimator_accuracy.cpp)
target_link_libraries(estimator_accuracy PRIVATE paxsense_common)
