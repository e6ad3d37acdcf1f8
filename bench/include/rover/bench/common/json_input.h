// JSON a user hands the bench (summary.json, run.json, a --features file), parsed with the
// same limits everywhere: nesting at most kMaxJsonDepth deep, and every parser error an
// InputError (exit 2) naming the file and the place.
#ifndef ROVER_BENCH_COMMON_JSON_INPUT_H_
#define ROVER_BENCH_COMMON_JSON_INPUT_H_

#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace rover::bench {

// How deep arrays and objects may nest: the bench's own files are at most 6 levels deep. The
// parser builds, and dump() and the destructor walk, a nested value recursively, so an input
// 100,000 levels deep would overflow the stack.
inline constexpr int kMaxJsonDepth = 64;

// `text` parsed; `where` (a file name) starts every error message. Throws InputError for text
// that is not JSON, nested deeper than kMaxJsonDepth, or holds a number beyond double's range.
nlohmann::json ParseJsonInput(std::string_view text, const std::string& where);

// The file at `path` read and parsed as ParseJsonInput does, naming the file in every error
// (also when it cannot be opened).
nlohmann::json ReadJsonInput(const std::filesystem::path& path);

}  // namespace rover::bench

#endif  // ROVER_BENCH_COMMON_JSON_INPUT_H_
