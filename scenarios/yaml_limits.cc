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

}  // namespace rover::scenarios
