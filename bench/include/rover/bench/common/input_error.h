// The error every reader and parser of user input throws: exit code 2, one message naming the
// file, key or line:column, what was expected and what was found. One type for the whole
// project, defined in rover/scenarios/input_error.h (scenarios/ throws it too); this header keeps the
// name bench/ has always used.
#ifndef ROVER_BENCH_COMMON_INPUT_ERROR_H_
#define ROVER_BENCH_COMMON_INPUT_ERROR_H_

#include "rover/scenarios/input_error.h"

namespace rover::bench {

using ::rover::InputError;

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_INPUT_ERROR_H_
