#include "common/util/version.hpp"

#include <catch2/catch.hpp>
#include <string>

TEST_CASE("the program version is CMake's project version", "[util]") {
  // PAXSENSE_PROJECT_VERSION: project(paxsense VERSION …) in CMakeLists.txt, which names the packages.
  CHECK(std::string(paxsense::kVersion) == PAXSENSE_PROJECT_VERSION);
}
