// estimator_accuracy's tables: one table's rides by condition, against the targets, and
// the bounds' summary lines; the rides as CSV when PAXSENSE_ACCURACY_ROWS names a file.
#pragma once

#include <vector>

#include "accuracy/ride.hpp"

namespace paxsense::bench {

void report(const char* heading, const std::vector<Row>& rows);

}  // namespace paxsense::bench
