#pragma once
// The paxsense version: the agent's (its upload header and start line), the server's (its start
// line and /metrics) and the packages'. CMake's project() version must be the same
// (tests/common/util/version_test.cpp checks).

namespace paxsense {

inline constexpr const char* kVersion = "0.1.0";

}  // namespace paxsense
