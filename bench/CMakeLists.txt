# Benchmarks print figures and assert nothing; run them by hand (see docs/performance.md).
add_executable(welch_bench welch_bench.cpp)
target_link_libraries(welch_bench PRIVATE paxsense_common)
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE paxsense_common)
# The accuracy benchmark's pieces (bench/accuracy/): settings, rides, bounds, tables.
add_library(paxsense_accuracy STATIC accuracy/settings.cpp accuracy/ride.cpp accuracy/bounds.cpp accuracy/gaussian_spectrum.cpp accuracy/report.cpp)
target_include_directories(paxsense_accuracy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(paxsense_accuracy PUBLIC paxsense_common)
add_executable(estimator_accuracy estimator_accuracy.cpp)
target_link_libraries(estimator_accuracy PRIVATE paxsense_accuracy)

# Capacity of one server (docs/performance.md): the shipped binary under load from the
# project's own clients.
add_library(paxsense_bench_support STATIC capacity/bench_server.cpp)
target_link_libraries(paxsense_bench_support PUBLIC paxsense_common paxsense_net)
add_executable(ingest_bench capacity/ingest_bench.cpp)
target_link_libraries(ingest_bench PRIVATE paxsense_bench_support paxsense_server)
add_executable(fanout_bench capacity/fanout_bench.cpp)
target_link_libraries(fanout_bench PRIVATE paxsense_bench_support paxsense_server)
add_executable(upload_path_bench capacity/upload_path_bench.cpp)
target_link_libraries(upload_path_bench PRIVATE paxsense_bench_support paxsense_server)
add_executable(growth_bench capacity/growth_bench.cpp)
target_link_libraries(growth_bench PRIVATE paxsense_bench_support paxsense_server)
add_executable(estimator_bench estimator_bench.cpp)
target_link_libraries(estimator_bench PRIVATE paxsense_common)
