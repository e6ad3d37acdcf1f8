// The limits every reader of a user's YAML keeps on what a document expands to. yaml-cpp keeps
// an alias as a reference to its anchor's node, so an alias inside its own anchor
// (`m: &m {a: *m}`) is a cycle that a walk of the document never leaves, and a few lines of
// aliases of aliases ("billion laughs") stand for billions of values. A reader checks its
// document with FindYamlLimitBreach before it walks or copies it, and reports a breach as bad
// input at the place given.
#ifndef ROVER_SCENARIOS_YAML_LIMITS_H_
#define ROVER_SCENARIOS_YAML_LIMITS_H_

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace rover::scenarios {

// A real scenario or suite is a few levels deep and a few thousand values (a feature list of
// 1,000 rocks is 5,000).
inline constexpr int kMaxYamlDepth = 64;
inline constexpr int64_t kMaxYamlNodes = 250'000;

// Where and how a document goes beyond the limits: the node at which the walk stopped
// (yaml-cpp's 0-based mark) and the two halves of an "expected ..., found ..." message.
struct YamlLimitBreach {
  int line = -1;
  int column = -1;
  std::string expected;
  std::string found;
};

// Walks `document` with aliases expanded, at most kMaxYamlDepth levels deep and
// kMaxYamlNodes values; the breach if it goes beyond either, else nothing.
std::optional<YamlLimitBreach> FindYamlLimitBreach(const YAML::Node& document);

// The first document of a text, and whether a second one follows (where it starts). Readers
// use this, not YAML::LoadAll: yaml-cpp 0.7's LoadAll never returns on a tag or an anchor
// followed by a stray ',' outside a flow collection ("!a ,"), which it reads as one more empty
// document after another, without end; this reads two documents at most. Throws
// YAML::Exception on a syntax error.
struct FirstYamlDocument {
  YAML::Node node;      // null when the text holds no document
  bool empty = true;    // no document at all
  bool more = false;    // a second document follows
  int more_line = -1;   // where it starts (0-based, yaml-cpp's mark)
  int more_column = -1;
};
FirstYamlDocument LoadFirstYamlDocument(const std::string& text);

// Where the first byte that is not part of valid UTF-8 lies in `text` (0-based line and byte
// column), if any. What a reader keeps ends up in JSON files (run.json's expanded scenario),
// which must be UTF-8: nlohmann's dump throws on any other text, after the whole run.
struct TextPosition {
  int line = 0;
  int column = 0;
};
std::optional<TextPosition> FindInvalidUtf8(std::string_view text);

}  // namespace rover::scenarios

#endif  // ROVER_SCENARIOS_YAML_LIMITS_H_
