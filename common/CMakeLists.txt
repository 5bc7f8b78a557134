# paxsense_common: the signal path, the models and the formats shared by agent, server and CLI.
include(${PAXSENSE_ROOT}/cmake/embed.cmake)
file(GLOB PAXSENSE_CAR_CLASS_FILES CONFIGURE_DEPENDS ${PAXSENSE_ROOT}/data/car_classes/*.json)
list(SORT PAXSENSE_CAR_CLASS_FILES)
paxsense_embed(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_car_classes.cpp
               NAMESPACE paxsense::embedded FUNCTION car_class_files FILES ${PAXSENSE_CAR_CLASS_FILES})

add_library(paxsense_common STATIC
  io/csv_log.cpp
  util/crc32.cpp
  util/time.cpp
  util/flags.cpp
  util/log_line.cpp
  dsp/fftw_planner.cpp
  dsp/window.cpp
  dsp/welch.cpp
  dsp/welch_correlation.cpp
  dsp/segmenter.cpp
  summary/summary.cpp
  summary/codec.cpp
  summary/ride_summarizer.cpp
  track/track_psd.cpp
  track/profile.cpp
  vehicle/car_class.cpp
  vehicle/beam_modes.cpp
  vehicle/half_car.cpp
  vehicle/discrete_half_car.cpp
  vehicle/two_dof.cpp
  sim/imu_model.cpp
  sim/line.cpp
  sim/line_simulator.cpp
  db/sqlite.cpp
  db/wal_gather_vfs.cpp
  db/wal_checkpointer.cpp
  estimate/occupancy.cpp
  estimate/model_bank.cpp
  estimate/welch_model.cpp
  estimate/speed_table.cpp
  estimate/level_terms_scan.cpp
  estimate/whittle_inflation.cpp
  estimate/search_terms.cpp
  estimate/estimator.cpp
  estimate/estimator_exact.cpp
  estimate/table_search.cpp
  estimate/table_search_models.cpp
  estimate/table_search_profile.cpp
  estimate/calibration.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_car_classes.cpp
)
target_include_directories(paxsense_common PUBLIC ${PAXSENSE_ROOT})
target_link_libraries(paxsense_common
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::FFTW3 SQLite::SQLite3)

# paxsense_net: Boost.Asio/Beast/SSL compiled once (separate compilation) plus the blocking
# HTTPS client. Only a handful of translation units include Beast; they all link this.
add_library(paxsense_net STATIC
  net/boost_src.cpp
  net/http_client.cpp
  net/ws_client.cpp
  net/tls.cpp
  net/crypto.cpp
)
target_include_directories(paxsense_net PUBLIC ${PAXSENSE_ROOT})
target_compile_definitions(paxsense_net PUBLIC BOOST_ASIO_SEPARATE_COMPILATION BOOST_BEAST_SEPARATE_COMPILATION
                                               BOOST_ASIO_NO_DEPRECATED)
target_link_libraries(paxsense_net PUBLIC Boost::headers OpenSSL::SSL OpenSSL::Crypto Threads::Threads)

# The estimator's per-bin likelihood kernels (estimate/level_terms.hpp) are written for
# `#pragma omp simd` (reductions the compiler may reorder; no OpenMP runtime is used). The
# estimator's own per-bin loops need -fno-trapping-math to be vectorised (nothing relies on
# floating-point traps); its search is built at -O3 (estimator_bench 24 10 table, alternating
# builds three times: cruise 34.8-35.3 against 35.9-37.2 us, whole ride 46.9-48.5 against
# 47.5-51.1 us at -O2; IEEE semantics are the same at both levels). The float kernels are built
# with -ffast-math, and on x86-64 with -mrecip (the division as a reciprocal estimate and a
# Newton step): their rounding, about 1e-6 of the terms' magnitudes, is far below the likelihood
# differences the search compares.
set_source_files_properties(estimate/estimator.cpp estimate/estimator_exact.cpp estimate/table_search.cpp estimate/table_search_models.cpp
                            estimate/table_search_profile.cpp estimate/search_terms.cpp estimate/whittle_inflation.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd;-fno-trapping-math")
set(PAXSENSE_SCAN_KERNEL_FLAGS -O3 -fopenmp-simd -ffast-math)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  list(APPEND PAXSENSE_SCAN_KERNEL_FLAGS -mrecip)
endif()
set_source_files_properties(estimate/level_terms_scan.cpp PROPERTIES COMPILE_OPTIONS "${PAXSENSE_SCAN_KERNEL_FLAGS}")
set(PAXSENSE_SCAN_KERNEL_FLAGS ${PAXSENSE_SCAN_KERNEL_FLAGS} PARENT_SCOPE)  # the kernel tests per ISA level build it alike

# paxsense_daemon: sd_notify for Type=notify services and their watchdog (Debian's
# libsystemd-dev), for the agent and the server.
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(paxsense_daemon STATIC daemon/systemd_notify.cpp)
target_include_directories(paxsense_daemon PUBLIC ${PAXSENSE_ROOT})
target_link_libraries(paxsense_daemon PRIVATE PkgConfig::SYSTEMD)
