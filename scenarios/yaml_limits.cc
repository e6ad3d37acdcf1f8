#include "rover/scenarios/yaml_limits.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <sstream>

namespace rover::scenarios {
namespace {

// Counts `node` and what it holds into *nodes; the first breach found, if any.
std::optional<YamlLimitBreach> Walk(const YAML::Node& node, int depth, int64_t* nodes) {
  auto breach = [&](std::string expected, std::string found) {
    return YamlLimitBreach{node.Mark().line, node.Mark().column, std::move(expected),
                           std::move(found)};
  };
  if (depth > kMaxYamlDepth) {
    return breach("values nested at most " + std::to_string(kMaxYamlDepth) + " deep",
                  "deeper nesting (an alias inside its own anchor?)");
  }
  if (++*nodes > kMaxYamlNodes) {
    return breach("at most " + std::to_string(kMaxYamlNodes) + " values with aliases expanded",
                  "more (aliases of aliases that multiply: a 'billion laughs' document?)");
  }
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) {
      if (auto b = Walk(item, depth + 1, nodes)) return b;
    }
  } else if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (auto b = Walk(it->first, depth + 1, nodes)) return b;
      if (auto b = Walk(it->second, depth + 1, nodes)) return b;
    }
  }
  return std::nullopt;
}

// Counts the documents of a parse and keeps where the second one starts.
class DocumentCounter : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ == 2) second_ = mark;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Value(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { Value(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string&) override {
    Value(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Value(mark);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Value(mark);
  }
  void OnMapEnd() override {}

  int documents() const { return documents_; }
  const YAML::Mark& second() const { return second_; }

 private:
  // The second document is placed at its first value (its start, a "---", if it has none).
  void Value(const YAML::Mark& mark) {
    if (documents_ == 2 && !second_value_) second_ = mark, second_value_ = true;
  }

  int documents_ = 0;
  YAML::Mark second_;
  bool second_value_ = false;
};

}  // namespace

FirstYamlDocument LoadFirstYamlDocument(const std::string& text) {
  FirstYamlDocument out;
  std::istringstream stream(text);
  YAML::Parser parser(stream);
  DocumentCounter counter;
  while (counter.documents() < 2 && parser.HandleNextDocument(counter)) {
  }
  if (counter.documents() == 0) return out;
  out.empty = false;
  out.node = YAML::Load(text);
  out.more = counter.documents() > 1;
  out.more_line = counter.second().line;
  out.more_column = counter.second().column;
  return out;
}

std::optional<YamlLimitBreach> FindYamlLimitBreach(const YAML::Node& document) {
  int64_t nodes = 0;
  return Walk(document, 0, &nodes);
}

std::optional<TextPosition> FindInvalidUtf8(std::string_view text) {
  TextPosition at;
  size_t line_start = 0;
  for (size_t i = 0; i < text.size();) {
    const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
    const unsigned char c = byte(i);
    // The length of the sequence c starts and the range of its second byte (RFC 3629: no
    // overlong forms, no surrogates, nothing beyond U+10FFFF).
    size_t length = 1;
    unsigned char low = 0x80, high = 0xbf;
    if (c < 0x80) {
      length = 1;
    } else if (c >= 0xc2 && c <= 0xdf) {
      length = 2;
    } else if (c >= 0xe0 && c <= 0xef) {
      length = 3;
      if (c == 0xe0) low = 0xa0;
      if (c == 0xed) high = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      length = 4;
      if (c == 0xf0) low = 0x90;
      if (c == 0xf4) high = 0x8f;
    } else {
      length = 0;
    }
    bool valid = length > 0 && i + length <= text.size();
    for (size_t k = 1; valid && k < length; ++k) {
      const unsigned char lo = k == 1 ? low : 0x80, hi = k == 1 ? high : 0xbf;
      valid = byte(i + k) >= lo && byte(i + k) <= hi;
    }
    if (!valid) {
      at.column = static_cast<int>(i - line_start);
      return at;
    }
    if (c == '\n') {
      ++at.line;
      line_start = i + 1;
    }
    i += length;
  }
  return std::nullopt;
}

}  // namespace rover::scenarios
