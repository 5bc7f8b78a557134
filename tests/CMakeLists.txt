# Catch2 tests, mirroring the source tree; one executable per layer plus integration tests.
find_package(Catch2 REQUIRED)

if(PAXSENSE_AGENT_ONLY)
  set(PAXSENSE_SERVER_BIN "")
  set(PAXSENSE_CLI_BIN "")
else()
  set(PAXSENSE_SERVER_BIN $<TARGET_FILE:paxsense-server>)
  set(PAXSENSE_CLI_BIN $<TARGET_FILE:paxsense>)
endif()
set(PAXSENSE_AGENT_BIN $<TARGET_FILE:paxsense-agent>)
configure_file(test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/test_paths.hpp.gen @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/include/test_paths.hpp INPUT ${CMAKE_CURRENT_BINARY_DIR}/test_paths.hpp.gen)

add_library(paxsense_test_main OBJECT main.cpp)
target_link_libraries(paxsense_test_main PUBLIC Catch2::Catch2)

function(paxsense_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} $<TARGET_OBJECTS:paxsense_test_main>)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE Catch2::Catch2 ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name} --order rand --rng-seed 20261213 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

if(NOT PAXSENSE_AGENT_ONLY)
paxsense_test(common_tests
  SOURCES common/io/csv_log_test.cpp common/util/time_test.cpp common/util/crc32_test.cpp common/util/log_line_test.cpp common/util/version_test.cpp common/dsp/welch_test.cpp common/dsp/welch_correlation_test.cpp common/dsp/segmenter_test.cpp
          common/summary/codec_test.cpp common/track/track_test.cpp common/vehicle/car_class_test.cpp
          common/vehicle/two_dof_test.cpp common/vehicle/half_car_test.cpp common/sim/line_simulator_test.cpp
          common/estimate/estimator_test.cpp common/estimate/table_search_test.cpp common/estimate/search_hint_test.cpp common/estimate/search_terms_test.cpp common/estimate/model_bank_test.cpp common/estimate/level_terms_test.cpp common/estimate/speed_table_test.cpp common/estimate/table_fit_test.cpp common/estimate/packed_row_test.cpp common/estimate/calibration_test.cpp common/estimate/whittle_inflation_test.cpp common/db/sqlite_test.cpp common/db/wal_gather_vfs_test.cpp common/db/wal_checkpointer_test.cpp common/net/tls_test.cpp support/simulated_ride.cpp
  LIBS paxsense_common paxsense_net)
target_compile_definitions(common_tests PRIVATE PAXSENSE_PROJECT_VERSION="${PROJECT_VERSION}")
# table_fit.hpp's loops carry `omp simd`, read as in estimator_table.cpp (common/CMakeLists.txt).
set_source_files_properties(common/estimate/table_fit_test.cpp PROPERTIES COMPILE_OPTIONS "-fopenmp-simd")

paxsense_test(server_tests
  SOURCES server/store/store_test.cpp server/store/commit_group_test.cpp server/store/interim_summaries_test.cpp server/work_pool_test.cpp server/http/router_test.cpp server/openapi_test.cpp server/feed/outbox_test.cpp
          server/feed/feed_hub_test.cpp server/tls_status_test.cpp server/metrics_test.cpp server/estimation_test.cpp server/server_flags_test.cpp support/flat_summary.cpp
          support/simulated_ride.cpp
  LIBS paxsense_server)

endif()

paxsense_test(agent_tests
  SOURCES agent/spool_test.cpp agent/config_test.cpp agent/lsm9ds1_test.cpp agent/fake_lsm9ds1.cpp agent/iio_source_test.cpp agent/raw_recorder_test.cpp agent/source_test.cpp
  LIBS paxsense_agent)

if(PAXSENSE_AGENT_ONLY)
  return()
endif()

# The likelihood kernels are built as x86-64-v4, v3 and baseline clones, and the loader gives
# common_tests the processor's best one only. Here the kernel TU is built for one level each,
# without clones, with the flags of common/CMakeLists.txt, and the kernel tests run on it; a
# level this processor lacks is reported as skipped.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(level x86-64 x86-64-v3 x86-64-v4)
    string(REPLACE "-" "_" id ${level})
    add_library(kernels_${id} OBJECT ${PAXSENSE_ROOT}/common/estimate/level_terms_scan.cpp)
    target_include_directories(kernels_${id} PRIVATE ${PAXSENSE_ROOT})
    target_compile_definitions(kernels_${id} PRIVATE PAXSENSE_KERNEL_ONE_ISA)
    target_compile_options(kernels_${id} PRIVATE ${PAXSENSE_SCAN_KERNEL_FLAGS} -march=${level})
    add_executable(kernel_tests_${id} common/estimate/level_terms_test.cpp common/estimate/level_terms_isa_main.cpp $<TARGET_OBJECTS:kernels_${id}>)
    target_include_directories(kernel_tests_${id} PRIVATE ${PAXSENSE_ROOT})
    target_compile_definitions(kernel_tests_${id} PRIVATE PAXSENSE_KERNEL_ISA="${level}")
    target_link_libraries(kernel_tests_${id} PRIVATE Catch2::Catch2)
    add_test(NAME kernel_tests_${id} COMMAND kernel_tests_${id} --order rand --rng-seed 20261213)
    set_tests_properties(kernel_tests_${id} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# Tests that run the real executables.
paxsense_test(integration_tests
  SOURCES integration/process.cpp integration/server_fixture.cpp integration/walking_skeleton_test.cpp integration/api_test.cpp integration/access_log_test.cpp integration/server_process_test.cpp integration/table_warmup_test.cpp integration/device_health_test.cpp integration/token_rotation_test.cpp
          integration/calibration_api_test.cpp integration/durability_test.cpp integration/feed_test.cpp integration/gtfs_rt_test.cpp integration/interim_summaries_test.cpp integration/agent_daemon_test.cpp integration/agent_faults_test.cpp integration/shutdown_test.cpp integration/tls_reload_test.cpp integration/server_daemon_test.cpp integration/notify_socket.cpp tools/cli_test.cpp support/flat_summary.cpp support/simulated_ride.cpp
  LIBS paxsense_server)
add_dependencies(integration_tests paxsense-server paxsense-agent paxsense paxsense_web)

# A short libFuzzer run of the summary decoder (scripts/fuzz.sh; clang from scripts/setup.sh).
find_program(PAXSENSE_CLANGXX clang++)
if(PAXSENSE_CLANGXX)
  add_test(NAME fuzz_summary_decoder_short
           COMMAND bash ${PAXSENSE_ROOT}/scripts/fuzz.sh summary 20 ${CMAKE_BINARY_DIR}/fuzz
           WORKING_DIRECTORY ${PAXSENSE_ROOT})
  set_tests_properties(fuzz_summary_decoder_short PROPERTIES TIMEOUT 300 ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()
if(PAXSENSE_CLANGXX)
  add_test(NAME fuzz_request_path_short
           COMMAND bash ${PAXSENSE_ROOT}/scripts/fuzz.sh request 30 ${CMAKE_BINARY_DIR}/fuzz
           WORKING_DIRECTORY ${PAXSENSE_ROOT})
  set_tests_properties(fuzz_request_path_short PROPERTIES TIMEOUT 900 ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()

# The web pages in Debian's chromium (headless, playwright-core from tests/js/node_modules)
# against a real server and simulated agents; screenshots in build/screenshots/.
find_program(PAXSENSE_NODE node)
if(PAXSENSE_NODE)
  add_test(NAME browser_tests COMMAND ${PAXSENSE_NODE} ${PAXSENSE_ROOT}/tests/js/browser_test.mjs ${CMAKE_BINARY_DIR}
           WORKING_DIRECTORY ${PAXSENSE_ROOT})
  set_tests_properties(browser_tests PROPERTIES TIMEOUT 600)
endif()

# The installed layout and the Debian packages (cmake/packaging.cmake).
add_test(NAME packaging COMMAND bash ${PAXSENSE_ROOT}/scripts/test-package.sh ${CMAKE_BINARY_DIR})
set_tests_properties(packaging PROPERTIES TIMEOUT 600)

# The Prometheus alerting rules (packaging/prometheus): promtool's checks and unit tests, and every
# metric they name served by this build's server.
add_test(NAME alert_rules COMMAND bash ${PAXSENSE_ROOT}/scripts/test-alert-rules.sh ${CMAKE_BINARY_DIR})
set_tests_properties(alert_rules PROPERTIES TIMEOUT 300)

# The agent's and the server's systemd units pass systemd-analyze verify.
find_program(PAXSENSE_SYSTEMD_ANALYZE systemd-analyze)
if(PAXSENSE_SYSTEMD_ANALYZE)
  add_test(NAME systemd_unit_verify COMMAND bash ${PAXSENSE_ROOT}/scripts/verify-unit.sh ${CMAKE_BINARY_DIR})
endif()
