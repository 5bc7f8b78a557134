#include "common/util/time.hpp"

#include <catch2/catch.hpp>

using namespace paxsense;

TEST_CASE("HTTP dates: IMF-fixdate both ways, whole seconds, malformed refused", "[util][time]") {
  CHECK(format_http_date(784111777000) == "Sun, 06 Nov 1994 08:49:37 GMT");
  CHECK(format_http_date(784111777999) == "Sun, 06 Nov 1994 08:49:37 GMT");
  CHECK(parse_http_date("Sun, 06 Nov 1994 08:49:37 GMT") == std::optional<std::int64_t>(784111777000));
  const std::int64_t t = 1796000123000;
  CHECK(parse_http_date(format_http_date(t)) == std::optional<std::int64_t>(t));
  CHECK_FALSE(parse_http_date("Sunday, 06-Nov-94 08:49:37 GMT"));
  CHECK_FALSE(parse_http_date("Sun, 06 Foo 1994 08:49:37 GMT"));
  CHECK_FALSE(parse_http_date("Sun, 06 Nov 1994 08:49:37 UTC"));
  CHECK_FALSE(parse_http_date(""));
}
