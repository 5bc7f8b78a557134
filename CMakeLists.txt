cmake_minimum_required(VERSION 3.25)
project(paxsense VERSION 0.1.0 LANGUAGES CXX)

option(PAXSENSE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(PAXSENSE_BUILD_BENCH "Build the benchmarks under bench/" ON)
# The car's build (cross-compiled for the Raspberry Pi: scripts/cross-arm64.sh): common, the
# agent and its tests only.
option(PAXSENSE_AGENT_ONLY "Build only the agent (and its tests)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

find_package(Threads REQUIRED)
find_package(Boost 1.81 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

# Every target includes project headers by path from the repository root:
# #include "common/dsp/welch.hpp".
set(PAXSENSE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(common)
add_subdirectory(agent)
if(PAXSENSE_AGENT_ONLY)
  set(PAXSENSE_BUILD_BENCH OFF)
else()
add_subdirectory(server)
add_subdirectory(tools)

# The web pages with their bundled chart library, ready to serve: build/web.
file(GLOB PAXSENSE_WEB_FILES CONFIGURE_DEPENDS ${PAXSENSE_ROOT}/web/*.html ${PAXSENSE_ROOT}/web/*.js ${PAXSENSE_ROOT}/web/*.css
     ${PAXSENSE_ROOT}/web/*.svg)
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/web/.bundled
  COMMAND ${CMAKE_COMMAND} -DSRC=${PAXSENSE_ROOT}/web -DOUT=${CMAKE_BINARY_DIR}/web -P ${PAXSENSE_ROOT}/cmake/bundle_web.cmake
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_BINARY_DIR}/web/.bundled
  DEPENDS ${PAXSENSE_WEB_FILES} ${PAXSENSE_ROOT}/web/package-lock.json ${PAXSENSE_ROOT}/cmake/bundle_web.cmake
  COMMENT "Bundling the web pages into ${CMAKE_BINARY_DIR}/web")
add_custom_target(paxsense_web ALL DEPENDS ${CMAKE_BINARY_DIR}/web/.bundled)
endif()
include(${PAXSENSE_ROOT}/cmake/packaging.cmake)
if(PAXSENSE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PAXSENSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
