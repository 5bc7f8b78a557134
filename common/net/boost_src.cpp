// The one translation unit that compiles Boost.Asio, Asio SSL and Beast (separate compilation):
// every other file that uses them includes only their headers, which then declare, not define.
#include <boost/asio/impl/src.hpp>
#include <boost/asio/ssl/impl/src.hpp>
#include <boost/beast/src.hpp>
