#include "rover/bench/common/json_input.h"

#include <fstream>
#include <sstream>

#include "rover/bench/common/input_error.h"

namespace rover::bench {

namespace {

// nlohmann's what() without its "[json.exception.parse_error.101] " tag.
std::string WithoutTag(const char* what) {
  std::string_view text(what);
  if (text.rfind("[json.exception.", 0) == 0) {
    const size_t end = text.find("] ");
    if (end != std::string_view::npos) text.remove_prefix(end + 2);
  }
  return std::string(text);
}

}  // namespace

nlohmann::json ParseJsonInput(std::string_view text, const std::string& where) {
  using json = nlohmann::json;
  const json::parser_callback_t depth_check = [&](int depth, json::parse_event_t event, json&) {
    if (depth >= kMaxJsonDepth && (event == json::parse_event_t::object_start ||
                                   event == json::parse_event_t::array_start)) {
      throw InputError(where + ": expected JSON nested at most " + std::to_string(kMaxJsonDepth) +
                       " levels deep, found deeper nesting");
    }
    return true;
  };
  try {
    return json::parse(text, depth_check);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    throw InputError(where + ": expected valid JSON, found " + WithoutTag(e.what()));
  }
}

nlohmann::json ReadJsonInput(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the file (missing or unreadable)");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseJsonInput(text.str(), path.string());
}

}  // namespace rover::bench
