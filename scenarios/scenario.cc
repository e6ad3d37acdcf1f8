#include "rover/scenarios/scenario.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "rover/core/number_text.h"
#include "rover/scenarios/memory_limit.h"
#include "rover/scenarios/raster_file.h"
#include "rover/scenarios/yaml_limits.h"

namespace rover::scenarios {
namespace {

namespace fs = std::filesystem;
using ordered_json = nlohmann::ordered_json;

constexpr double kInf = std::numeric_limits<double>::infinity();
// A heightfield larger than this is refused (a typo in resolution, not a world): 256 MB of
// float samples.
constexpr double kMaxSamples = 64e6;
constexpr size_t kMaxWaypoints = 10000;
// What a scene takes per rock (the Rock, its MuJoCo geom in the model and the data, its line of
// scene.xml), per heightfield sample (the terrain's, the LiDAR's and MuJoCo's copies) and per
// cell of map.cell_size over the terrain (the ground truth's layers, the speed maps, the
// planner's grids), for the memory estimate of a scenario before any of it is built.
constexpr double kBytesPerRock = 4096;
constexpr double kBytesPerSample = 32;
constexpr double kBytesPerMapCell = 128;

// ---- A YAML document with the provenance of every node -------------------------------------
//
// yaml-cpp's nodes carry a Mark, but --set replaces parts of the tree with values that come
// from the command line, and a message must name the --set then. So the document is copied
// into this small tree, each node knowing where it came from.

struct Origin {
  std::shared_ptr<const std::string> source;  // the file, or "--set KEY=VALUE"
  int line = -1, column = -1;                 // 0-based (yaml-cpp's Mark); -1: no position
};

struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string text;   // a scalar's text
  bool plain = true;  // an unquoted scalar without a tag: its type is resolved from its text
  Origin origin;
  std::vector<std::string> keys;  // a mapping's keys, in document order
  std::vector<Origin> key_origins;
  std::vector<Node> items;  // a mapping's values (keys[i] -> items[i]) or a sequence's items
};

[[noreturn]] void Fail(const Origin& at, const std::string& path, const std::string& expected,
                       const std::string& found);

// The copy of a document that FindYamlLimitBreach found within the limits.
Node CopyYaml(const YAML::Node& y, const std::shared_ptr<const std::string>& source,
              bool positions) {
  Node n;
  n.origin.source = source;
  if (positions) {
    n.origin.line = y.Mark().line;
    n.origin.column = y.Mark().column;
  }
  switch (y.Type()) {
    case YAML::NodeType::Scalar:
      n.kind = Node::Kind::kScalar;
      n.text = y.Scalar();
      n.plain = y.Tag() == "?";
      break;
    case YAML::NodeType::Sequence:
      n.kind = Node::Kind::kSequence;
      for (const YAML::Node& item : y) {
        n.items.push_back(CopyYaml(item, source, positions));
      }
      break;
    case YAML::NodeType::Map:
      n.kind = Node::Kind::kMap;
      for (auto it = y.begin(); it != y.end(); ++it) {
        Origin key_origin{source, positions ? it->first.Mark().line : -1,
                          positions ? it->first.Mark().column : -1};
        if (!it->first.IsScalar()) {
          // Reported when the mapping is read: a key that is not text is never a known key.
          n.keys.push_back("<a " + std::string(it->first.IsMap() ? "mapping" : "list") + ">");
        } else {
          n.keys.push_back(it->first.Scalar());
        }
        n.key_origins.push_back(key_origin);
        n.items.push_back(CopyYaml(it->second, source, positions));
      }
      break;
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return n;
}

// A whole document's copy, within the limits of rover/scenarios/yaml_limits.h (bad input
// beyond them).
Node FromYaml(const YAML::Node& y, const std::shared_ptr<const std::string>& source,
              bool positions) {
  if (const std::optional<YamlLimitBreach> breach = FindYamlLimitBreach(y)) {
    Fail({source, positions ? breach->line : -1, positions ? breach->column : -1}, "",
         breach->expected, breach->found);
  }
  return CopyYaml(y, source, positions);
}

// ---- Messages --------------------------------------------------------------------------------

// `SOURCE:LINE:COLUMN: path: message`.
[[noreturn]] void FailWith(const Origin& at, const std::string& path, const std::string& message) {
  const std::string source = at.source ? *at.source : std::string("<scenario>");
  std::string m = source;
  if (at.line >= 0) m += ":" + std::to_string(at.line + 1) + ":" + std::to_string(at.column + 1);
  m += ": ";
  if (!path.empty()) m += path + ": ";
  m += message;
  throw ScenarioError(m, source, at.line >= 0 ? at.line + 1 : 0, at.line >= 0 ? at.column + 1 : 0,
                      path);
}

[[noreturn]] void Fail(const Origin& at, const std::string& path, const std::string& expected,
                       const std::string& found) {
  FailWith(at, path, "expected " + expected + ", found " + found);
}

bool LooksNumeric(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.' ||
          c == 'e' || c == 'E')) {
      return false;
    }
  }
  return std::isdigit(static_cast<unsigned char>(s[0])) || s[0] == '-' || s[0] == '+' ||
         s[0] == '.';
}

bool IsInfOrNan(std::string_view s) {
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) s.remove_prefix(1);
  return s == ".inf" || s == ".Inf" || s == ".INF" || s == ".nan" || s == ".NaN" || s == ".NAN";
}

bool IsBool(std::string_view s) {
  return s == "true" || s == "True" || s == "TRUE" || s == "false" || s == "False" || s == "FALSE";
}

// A plain scalar's number, by YAML's core schema (decimal; .inf and .nan are numbers, but
// never finite). nullopt if the scalar is not a number.
std::optional<double> ParseNumber(const Node& n) {
  if (n.kind != Node::Kind::kScalar || !n.plain) return std::nullopt;
  std::string_view s = n.text;
  if (IsInfOrNan(s)) return std::numeric_limits<double>::quiet_NaN();
  if (!LooksNumeric(s)) return std::nullopt;
  if (s[0] == '+') s.remove_prefix(1);
  double v = 0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ptr != s.data() + s.size()) return std::nullopt;
  if (ec == std::errc::result_out_of_range) return std::numeric_limits<double>::quiet_NaN();
  if (ec != std::errc()) return std::nullopt;
  return v;
}

bool IsNumber(const Node& n) { return ParseNumber(n).has_value(); }

// What a node is, for "found ...".
std::string Found(const Node& n) {
  switch (n.kind) {
    case Node::Kind::kNull:
      return "nothing";
    case Node::Kind::kScalar:
      if (!n.plain) return "the string \"" + n.text + "\"";
      if (IsNumber(n) || IsBool(n.text)) return n.text;
      return "'" + n.text + "'";
    case Node::Kind::kSequence:
      if (n.items.empty()) return "an empty list";
      return "a list of " + std::to_string(n.items.size()) +
             (n.items.size() == 1 ? " item" : " items");
    case Node::Kind::kMap:
      return "a mapping";
  }
  return "?";
}

size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string Join(const std::vector<std::string_view>& words) {
  std::string s;
  for (std::string_view w : words) s += (s.empty() ? "" : ", ") + std::string(w);
  return s;
}

std::string Child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

// ---- Typed reading with checks ---------------------------------------------------------------

// A value at a dotted path; node is nullptr when the key is absent. `at` is where a message
// points: the node, the key of a null value (yaml-cpp marks a null at the next token), or the
// enclosing mapping of an absent key.
struct Item {
  const Node* node = nullptr;
  std::string path;
  Origin at;
  bool present() const { return node != nullptr; }
};

[[noreturn]] void FailMissing(const Item& it, const std::string& expected) {
  Fail(it.at, it.path, expected + " (required)", "no such key");
}

struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  std::string unit;
  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string Describe(bool integer, bool plural = false) const {
    std::string s =
        integer ? (plural ? "integers" : "an integer") : (plural ? "numbers" : "a number");
    if (lo == -kInf && hi == kInf) {
      if (!integer) s = plural ? "finite numbers" : "a finite number";
    } else if (hi == kInf) {
      s += (lo_open ? " > " : " >= ") + ReadableText(lo);
    } else if (lo == -kInf) {
      s += (hi_open ? " < " : " <= ") + ReadableText(hi);
    } else {
      s += std::string(" in ") + (lo_open ? "(" : "[") + ReadableText(lo) + ", " +
           ReadableText(hi) + (hi_open ? ")" : "]");
    }
    if (!unit.empty()) s += " (" + unit + ")";
    return s;
  }
};

Range R(double lo, double hi, bool lo_open, bool hi_open, std::string unit) {
  return {lo, hi, lo_open, hi_open, std::move(unit)};
}
Range Positive(double hi, std::string unit) { return R(0, hi, true, false, std::move(unit)); }
Range NonNegative(double hi, std::string unit) { return R(0, hi, false, false, std::move(unit)); }
Range Finite(std::string unit) { return R(-kInf, kInf, false, false, std::move(unit)); }

double Number(const Item& it, const Range& r, std::optional<double> def = std::nullopt,
              bool integer = false) {
  if (!it.present()) {
    if (def) return *def;
    FailMissing(it, r.Describe(integer));
  }
  const std::optional<double> v = ParseNumber(*it.node);
  if (!v || !std::isfinite(*v) || !r.Contains(*v) || (integer && *v != std::floor(*v))) {
    Fail(it.at, it.path, r.Describe(integer), Found(*it.node));
  }
  return *v;
}

bool IsString(const Node& n) {
  if (n.kind != Node::Kind::kScalar) return false;
  return !n.plain || !(IsNumber(n) || IsBool(n.text));
}

std::string String(const Item& it, const std::string& expected,
                   std::optional<std::string> def = std::nullopt) {
  if (!it.present()) {
    if (def) return *def;
    FailMissing(it, expected);
  }
  if (!IsString(*it.node)) Fail(it.at, it.path, expected, Found(*it.node));
  return it.node->text;
}

std::string Choice(const Item& it, const std::vector<std::string_view>& choices,
                   std::optional<std::string> def = std::nullopt) {
  const std::string expected = "one of " + Join(choices);
  const std::string s = String(it, expected, std::move(def));
  if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
    Fail(it.at, it.path, expected, Found(*it.node));
  }
  return s;
}

Item ItemAt(const Node& list, size_t k, const std::string& path) {
  const Node& n = list.items[k];
  return {&n, Child(path, std::to_string(k)), n.kind == Node::Kind::kNull ? list.origin : n.origin};
}

// A list of exactly `ranges.size()` numbers, e.g. [x, y].
std::vector<double> Numbers(const Item& it, const std::string& shape,
                            const std::vector<Range>& ranges,
                            std::optional<std::vector<double>> def = std::nullopt) {
  const bool same = std::all_of(ranges.begin(), ranges.end(), [&](const Range& r) {
    return r.Describe(false) == ranges[0].Describe(false);
  });
  const std::string expected =
      "a list " + shape + " of " + (same ? ranges[0].Describe(false, true) : "numbers");
  if (!it.present()) {
    if (def) return *def;
    FailMissing(it, expected);
  }
  if (it.node->kind != Node::Kind::kSequence || it.node->items.size() != ranges.size()) {
    Fail(it.at, it.path, expected, Found(*it.node));
  }
  std::vector<double> v;
  for (size_t k = 0; k < ranges.size(); ++k) {
    v.push_back(Number(ItemAt(*it.node, k, it.path), ranges[k]));
  }
  return v;
}

// A mapping whose keys are all known. A null value (`controller:`) or an absent key reads as
// an empty mapping.
class MapView {
 public:
  // `owner` says whose keys these are in messages ("the keys of a hill"); empty: none.
  MapView(Item item, std::vector<std::string_view> keys, std::string owner = "")
      : item_(std::move(item)) {
    if (!item_.present() || item_.node->kind == Node::Kind::kNull) return;
    const std::string known = "one of " + Join(keys) + (owner.empty() ? "" : " (" + owner + ")");
    if (item_.node->kind != Node::Kind::kMap) {
      Fail(item_.at, item_.path, "a mapping with keys " + known.substr(7), Found(*item_.node));
    }
    const Node& m = *item_.node;
    for (size_t k = 0; k < m.keys.size(); ++k) {
      const std::string& key = m.keys[k];
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string found = "unknown key '" + key + "'";
        for (std::string_view candidate : keys) {
          if (EditDistance(key, candidate) <= (candidate.size() >= 4 ? 2u : 1u)) {
            found += " (did you mean '" + std::string(candidate) + "'?)";
            break;
          }
        }
        Fail(m.key_origins[k], Child(item_.path, key), known, found);
      }
      for (size_t first = 0; first < k; ++first) {
        if (m.keys[first] == key) {
          const Origin& o = m.key_origins[first];
          Fail(m.key_origins[k], Child(item_.path, key), "each key once",
               "a second '" + key + "'" +
                   (o.line >= 0 ? " (the first is on line " + std::to_string(o.line + 1) + ")"
                                : std::string()));
        }
      }
    }
  }

  // A view of a mapping that has been checked already (by another MapView).
  static MapView Checked(Item item) { return MapView(std::move(item)); }

  Item Get(std::string_view key) const {
    const std::string path = Child(item_.path, key);
    if (!item_.present() || item_.node->kind != Node::Kind::kMap) return {nullptr, path, item_.at};
    const Node& m = *item_.node;
    for (size_t k = 0; k < m.keys.size(); ++k) {
      if (m.keys[k] != key) continue;
      const Node& v = m.items[k];
      return {&v, path, v.kind == Node::Kind::kNull ? m.key_origins[k] : v.origin};
    }
    // Absent: point at the mapping itself (its first key for a block mapping).
    return {nullptr, path, item_.at};
  }
  bool Has(std::string_view key) const { return Get(key).present(); }
  const Item& item() const { return item_; }

 private:
  explicit MapView(Item item) : item_(std::move(item)) {}
  Item item_;
};

// The keys of `item` without checking them (to read `type` before knowing which keys a
// feature may have). Fails unless it is a mapping (or null/absent).
Item RawGet(const Item& item, std::string_view key, const std::string& what) {
  if (item.present() && item.node->kind != Node::Kind::kMap &&
      item.node->kind != Node::Kind::kNull) {
    Fail(item.at, item.path, what, Found(*item.node));
  }
  if (!item.present() || item.node->kind == Node::Kind::kNull) {
    return {nullptr, Child(item.path, key), item.at};
  }
  const Node& m = *item.node;
  for (size_t k = 0; k < m.keys.size(); ++k) {
    if (m.keys[k] == key) {
      const Node& v = m.items[k];
      return {&v, Child(item.path, key), v.kind == Node::Kind::kNull ? m.key_origins[k] : v.origin};
    }
  }
  return {nullptr, Child(item.path, key), item.at};
}

// ---- --set -----------------------------------------------------------------------------------

std::vector<std::string> SplitKey(const std::string& key) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

void ApplySet(Node& root, const Setting& set) {
  const auto source = std::make_shared<const std::string>("--set " + set.first + "=" + set.second);
  const Origin origin{source, -1, -1};
  const std::vector<std::string> parts = SplitKey(set.first);
  if (set.first.empty() ||
      std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
    Fail(origin, "", "KEY=VALUE with a dotted key such as lidar.range_noise",
         "the key '" + set.first + "'");
  }
  if (FindInvalidUtf8(set.first) || FindInvalidUtf8(set.second)) {
    Fail(origin, "", "text in UTF-8", "a byte that is not");
  }
  Node value;
  try {
    const FirstYamlDocument doc = LoadFirstYamlDocument(set.second);
    if (doc.more) Fail(origin, set.first, "one YAML value", "several YAML documents");
    if (!doc.empty) value = FromYaml(doc.node, source, /*positions=*/false);
  } catch (const YAML::Exception& e) {
    Fail(origin, set.first, "a YAML value (a number, text, [list] or {mapping})",
         "invalid YAML (" + e.msg + ")");
  }
  value.origin = origin;

  Node* cur = &root;
  std::string path;
  for (size_t k = 0; k < parts.size(); ++k) {
    const std::string& part = parts[k];
    const bool last = k + 1 == parts.size();
    const std::string child_path = Child(path, part);
    if (cur->kind == Node::Kind::kNull) {
      if (!part.empty() && std::all_of(part.begin(), part.end(), [](char c) {
            return std::isdigit(static_cast<unsigned char>(c));
          })) {
        Fail(origin, child_path, "an index into a list", "no list at '" + path + "'");
      }
      cur->kind = Node::Kind::kMap;  // a section the file leaves out (or an empty file)
      if (cur != &root) cur->origin = origin;
    }
    if (cur->kind == Node::Kind::kScalar) {
      Fail(origin, child_path, "a key inside a mapping or a list",
           "'" + (path.empty() ? std::string("the document") : path) + "' holds a single value");
    }
    Node* next = nullptr;
    if (cur->kind == Node::Kind::kMap) {
      for (size_t e = 0; e < cur->keys.size(); ++e) {
        if (cur->keys[e] == part) next = &cur->items[e];
      }
      if (next == nullptr) {
        // A key the file leaves out: added here, and checked (known or not) with the rest.
        cur->keys.push_back(part);
        cur->key_origins.push_back(origin);
        cur->items.emplace_back();
        next = &cur->items.back();
        next->origin = origin;
      }
    } else {  // a sequence: an index, or the name of an item
      const size_t n = cur->items.size();
      size_t index = n;
      const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), index);
      if (ec != std::errc() || ptr != part.data() + part.size()) {
        index = n;
        for (size_t e = 0; e < n; ++e) {
          const Node& item = cur->items[e];
          for (size_t q = 0; item.kind == Node::Kind::kMap && q < item.keys.size(); ++q) {
            if (item.keys[q] == "name" && item.items[q].kind == Node::Kind::kScalar &&
                item.items[q].text == part) {
              index = e;
            }
          }
        }
      }
      if (index >= n) {
        Fail(origin, child_path,
             n == 0 ? std::string("an item of a list, which is empty")
                    : "an index 0.." + std::to_string(n - 1) + " or the name of an item of '" +
                          path + "'",
             "'" + part + "'");
      }
      next = &cur->items[index];
    }
    if (last) {
      *next = value;
    } else {
      cur = next;
    }
    path = child_path;
  }
}

// ---- The scenario ----------------------------------------------------------------------------

constexpr std::string_view kFeatureNames[] = {"hill", "crater", "bumps",     "rough_slope",
                                              "step", "rock",   "rock_field"};

sim::FeatureType FeatureTypeOf(const std::string& name) {
  for (size_t k = 0; k < std::size(kFeatureNames); ++k) {
    if (kFeatureNames[k] == name) return static_cast<sim::FeatureType>(k);
  }
  return sim::FeatureType::kHill;  // not reached: Choice checked the name
}

// Keys beyond type, name and center, per feature type.
std::vector<std::string_view> FeatureKeys(sim::FeatureType t) {
  using T = sim::FeatureType;
  switch (t) {
    case T::kHill:
      return {"radius", "height"};
    case T::kCrater:
      return {"radius", "depth", "rim_height"};
    case T::kBumps:
      return {"size", "height", "wavelength"};
    case T::kRoughSlope:
      return {"size", "slope", "roughness", "yaw"};
    case T::kStep:
      return {"size", "height", "yaw"};
    case T::kRock:
      return {"size", "yaw", "shape"};
    case T::kRockField:
      return {"radius", "k", "min_diameter", "max_diameter"};
  }
  return {};
}

bool ValidName(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}
const char* kNameRule = "a name of 1 to 64 letters, digits, '_', '-' or '.'";

struct Extent {
  double half_x, half_y;
};

void CheckInside(const Item& it, double x, double y, const Extent& e, const std::string& what) {
  if (std::abs(x) <= e.half_x && std::abs(y) <= e.half_y) return;
  Fail(it.at, it.path,
       what + " inside the terrain (|x| <= " + ReadableText(e.half_x) +
           ", |y| <= " + ReadableText(e.half_y) + " m)",
       "[" + ReadableText(x) + ", " + ReadableText(y) + "]");
}

sim::Feature ReadFeature(const Item& it, size_t index, const Extent& extent) {
  const std::string what = "a feature mapping {type: ..., center: [x, y], ...}";
  const std::string type_name =
      Choice(RawGet(it, "type", what),
             std::vector<std::string_view>(std::begin(kFeatureNames), std::end(kFeatureNames)));
  sim::Feature f;
  f.type = FeatureTypeOf(type_name);
  std::vector<std::string_view> keys = {"type", "name", "center"};
  for (std::string_view k : FeatureKeys(f.type)) keys.push_back(k);
  const MapView m(it, keys, "the keys of a " + type_name);

  f.name = String(m.Get("name"), kNameRule, type_name + "_" + std::to_string(index));
  if (!ValidName(f.name)) Fail(m.Get("name").at, m.Get("name").path, kNameRule, "'" + f.name + "'");
  const std::vector<double> c = Numbers(m.Get("center"), "[x, y]", {Finite("m"), Finite("m")});
  f.center_x = c[0], f.center_y = c[1];
  CheckInside(m.Get("center"), f.center_x, f.center_y, extent, "a point");

  const Range length = Positive(1e4, "m");
  const Range yaw = R(-360, 360, false, false, "deg");
  using T = sim::FeatureType;
  switch (f.type) {
    case T::kHill:
      f.radius = Number(m.Get("radius"), length);
      f.height = Number(m.Get("height"), Positive(1e3, "m"));
      break;
    case T::kCrater:
      f.radius = Number(m.Get("radius"), length);
      f.depth = Number(m.Get("depth"), NonNegative(1e3, "m"));
      f.rim_height = Number(m.Get("rim_height"), NonNegative(1e3, "m"), 0.0);
      break;
    case T::kBumps: {
      const std::vector<double> s = Numbers(m.Get("size"), "[x, y]", {length, length});
      f.size_x = s[0], f.size_y = s[1];
      f.height = Number(m.Get("height"), Positive(1e2, "m, peak to trough"));
      const double shorter = std::min(f.size_x, f.size_y);
      f.wavelength =
          Number(m.Get("wavelength"), Positive(shorter, "m, at most the shorter side of size"));
      break;
    }
    case T::kRoughSlope: {
      const std::vector<double> s = Numbers(m.Get("size"), "[length, width]", {length, length});
      f.size_x = s[0], f.size_y = s[1];
      f.slope_deg = Number(m.Get("slope"), R(0, 80, false, true, "deg"));
      f.roughness = Number(m.Get("roughness"), NonNegative(10, "m RMS"));
      f.yaw_deg = Number(m.Get("yaw"), yaw, 0.0);
      break;
    }
    case T::kStep: {
      const std::vector<double> s = Numbers(m.Get("size"), "[length, width]", {length, length});
      f.size_x = s[0], f.size_y = s[1];
      f.height = Number(m.Get("height"), R(-1e2, 1e2, false, false, "m, < 0 for a pit"));
      f.yaw_deg = Number(m.Get("yaw"), yaw, 0.0);
      break;
    }
    case T::kRock: {
      const Range rock = Positive(1e2, "m");
      const std::vector<double> s =
          Numbers(m.Get("size"), "[length, width, height]", {rock, rock, rock});
      f.size_x = s[0], f.size_y = s[1], f.height = s[2];
      f.yaw_deg = Number(m.Get("yaw"), yaw, 0.0);
      f.shape = Choice(m.Get("shape"), {"box", "ellipsoid"}, "box") == "box"
                    ? sim::RockShape::kBox
                    : sim::RockShape::kEllipsoid;
      break;
    }
    case T::kRockField:
      f.radius = Number(m.Get("radius"), length);
      f.k = Number(m.Get("k"), R(0, 1, true, true, "rock area fraction"));
      f.min_diameter = Number(m.Get("min_diameter"), Positive(1e2, "m"), 0.1);
      f.max_diameter = Number(m.Get("max_diameter"),
                              R(f.min_diameter, 1e2, true, false, "m, > min_diameter"), 1.0);
      break;
  }
  return f;
}

// Bad input at `it` when `bytes` exceed the input memory limit (rover/scenarios/memory_limit.h).
void CheckMemory(const Item& it, const std::string& what, double bytes) {
  const double limit = static_cast<double>(InputMemoryLimit());
  if (bytes <= limit) return;
  Fail(it.at, it.path,
       "what fits in the " + MegabytesText(limit) + " of memory one input may take",
       what + ", about " + MegabytesText(bytes));
}

constexpr std::string_view kDatumNames[] = {"median", "min", "file"};

// Each no-data (NaN) post takes the height of the nearest post with data, nearest in steps
// between 4-neighbours: a breadth-first wave from every post with data at once, in row-major
// order, so that ties go the same way on every run. Some post must have data.
void FillNearest(RasterValues& h) {
  const Eigen::Index rows = h.rows(), cols = h.cols();
  std::vector<Eigen::Index> wave;
  wave.reserve(static_cast<size_t>(h.size()));
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    if (!std::isnan(h.data()[k])) wave.push_back(k);
  }
  for (size_t next = 0; next < wave.size(); ++next) {
    const Eigen::Index k = wave[next], r = k / cols, c = k % cols;
    const Eigen::Index neighbours[4][2] = {{r - 1, c}, {r, c - 1}, {r, c + 1}, {r + 1, c}};
    for (const auto& [nr, nc] : neighbours) {
      if (nr < 0 || nc < 0 || nr >= rows || nc >= cols) continue;
      float& v = h(nr, nc);
      if (!std::isnan(v)) continue;
      v = h.data()[k];
      wave.push_back(nr * cols + nc);
    }
  }
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Interval(double lo, double hi) {
  return "[" + ReadableText(lo) + ", " + ReadableText(hi) + "]";
}

// The directory a relative path given at `at` is relative to: the scenario file's, or the
// current directory for a --set.
fs::path BaseDirectory(const Origin& at) {
  const std::string source = at.source ? *at.source : std::string();
  if (source.empty() || source.rfind("--set ", 0) == 0) return fs::current_path();
  return fs::absolute(fs::path(source)).parent_path();
}

// terrain.base {type: dem, ...}: opens the DEM, checks the keys against what it holds, and
// reads the crop under the terrain into t.posts (FORMAT.md).
void ReadDemBase(const Item& base_item, sim::TerrainSpec& t, std::optional<DemBase>& dem) {
  const MapView b(base_item,
                  {"type", "file", "origin", "datum", "nodata", "resolution", "z_scale",
                   "z_offset", "bytes", "sha256"},
                  "the keys of a dem base");
  DemBase d;
  const Item file_item = b.Get("file");
  const std::string file_text =
      String(file_item, "the DEM's path (a string, relative to the scenario file)");
  if (file_text.empty()) Fail(file_item.at, file_item.path, "the DEM's path", "an empty string");
  d.file = fs::path(file_text);
  if (d.file.is_relative()) d.file = BaseDirectory(file_item.at) / d.file;
  d.file = fs::absolute(d.file).lexically_normal();
  const std::string file = d.file.string();
  // The reader's messages name the file; they are reported at the key.
  auto at_file = [&](const auto& read) {
    try {
      return read();
    } catch (const ScenarioError&) {
      throw;
    } catch (const InputError& e) {
      FailWith(file_item.at, file_item.path, e.what());
    }
  };
  const RasterFile raster = at_file([&] { return OpenRasterFile(d.file); });
  const DemSamples samples = at_file([&] { return DemSamplesOf(raster); });
  d.format = raster.format;

  // Where its posts are: the file's georeferencing, or terrain.base.resolution.
  RasterGeoreference g;
  const Item res_item = b.Get("resolution");
  if (raster.georef) {
    g = *raster.georef;
    d.crs = g.crs_name;
    if (res_item.present()) {
      const double r = Number(res_item, Positive(1e4, "m"));
      if (std::abs(r - g.pixel_x) > 1e-9 * g.pixel_x ||
          std::abs(r - g.pixel_y) > 1e-9 * g.pixel_y) {
        Fail(res_item.at, res_item.path,
             "no resolution: " + file + " is georeferenced, its pixels are " +
                 ReadableText(g.pixel_x) + " x " + ReadableText(g.pixel_y) + " m",
             res_item.node->text);
      }
    }
  } else {
    if (!res_item.present()) {
      FailMissing(res_item, "the DEM's pixel spacing in m (" + file +
                                " has no georeferencing; its south-west corner is then at x, y "
                                "= 0, 0)");
    }
    d.resolution = Number(res_item, Positive(1e4, "m"));
    g.pixel_x = g.pixel_y = *d.resolution;
    g.north = static_cast<double>(raster.rows) * *d.resolution;
  }
  const double px = g.pixel_x, py = g.pixel_y;

  // Heights: the file's own, or counts scaled by z_scale and z_offset.
  SampleTransform transform{samples.scale, samples.offset, /*finite=*/true};
  const Item z_scale = b.Get("z_scale"), z_offset = b.Get("z_offset");
  if (samples.counts) {
    d.z_scale = Number(z_scale, R(-1e6, 1e6, false, false, "m per count, not 0"), 0.001);
    if (*d.z_scale == 0.0) Fail(z_scale.at, z_scale.path, "a non-zero number (m per count)", "0");
    d.z_offset = Number(z_offset, R(-1e6, 1e6, false, false, "m"), 0.0);
    transform = {*d.z_scale, *d.z_offset, true};
  } else {
    for (const Item& it : {z_scale, z_offset}) {
      if (!it.present()) continue;
      Fail(it.at, it.path,
           "no z_scale or z_offset: " + file + " holds heights (" + raster.Describe() +
               (raster.scale || raster.offset || !raster.unit.empty() ? ", scaled by the file"
                                                                      : ", in metres") +
               "); they are for 16-bit counts without units",
           Found(*it.node));
    }
  }

  const std::string datum = Choice(b.Get("datum"), {"median", "min", "file"}, "median");
  d.datum = datum == "median" ? DemDatum::kMedian
            : datum == "min"  ? DemDatum::kMin
                              : DemDatum::kFile;
  d.fill_nearest = Choice(b.Get("nodata"), {"error", "nearest"}, "error") == "nearest";

  const FileDigest digest = at_file([&] { return DigestFiles(raster.files); });
  d.bytes = digest.bytes;
  d.sha256 = digest.sha256;
  if (const Item it = b.Get("bytes"); it.present()) {
    const double bytes = Number(it, NonNegative(9e15, "bytes"), std::nullopt, /*integer=*/true);
    if (bytes != static_cast<double>(d.bytes)) {
      Fail(it.at, it.path,
           "the DEM's size now, " + std::to_string(d.bytes) + " bytes (" + file +
               " changed since the scenario recorded it)",
           it.node->text);
    }
  }
  if (const Item it = b.Get("sha256"); it.present()) {
    const std::string sha = String(it, "the DEM's SHA-256 (64 hex digits)");
    if (Lower(sha) != d.sha256) {
      Fail(it.at, it.path,
           "the DEM's SHA-256 now, " + d.sha256 + " (" + file +
               " changed since the scenario recorded it)",
           "'" + sha + "'");
    }
  }

  // The posts must be dense enough to be terrain, not a few planes.
  const double shorter = std::min(t.size_x, t.size_y);
  if (std::max(px, py) > 0.25 * shorter) {
    Fail(file_item.at, file_item.path,
         "a DEM whose posts are at most a quarter of the terrain's shorter side (" +
             ReadableText(shorter) + " m) apart, 4 or more post intervals across it",
         "posts " + ReadableText(px) + " x " + ReadableText(py) + " m apart in " + file);
  }

  // The crop: the posts around the terrain's extent, centred on `origin`.
  const Item origin_item = b.Get("origin");
  const double centre_x = g.west + 0.5 * static_cast<double>(raster.cols) * px;
  const double centre_y = g.north - 0.5 * static_cast<double>(raster.rows) * py;
  const std::vector<double> o = Numbers(origin_item, "[x, y]", {Finite("m"), Finite("m")},
                                        std::vector<double>{centre_x, centre_y});
  d.origin_x = o[0], d.origin_y = o[1];
  const double hx = 0.5 * t.size_x, hy = 0.5 * t.size_y;
  // In post spacings from the first post; within 1e-7 of a post is on it (HeightPosts).
  const double c0 = std::floor((o[0] - hx - g.PostX(0)) / px + 1e-7);
  const double c1 = std::ceil((o[0] + hx - g.PostX(0)) / px - 1e-7);
  const double r0 = std::floor((g.PostY(0) - (o[1] + hy)) / py + 1e-7);
  const double r1 = std::ceil((g.PostY(0) - (o[1] - hy)) / py - 1e-7);
  const auto cols = static_cast<double>(raster.cols), rows = static_cast<double>(raster.rows);
  if (!(c0 >= 0 && r0 >= 0 && c1 <= cols - 1 && r1 <= rows - 1)) {
    Fail(origin_item.at, origin_item.path,
         "the terrain inside the DEM's posts, x in " +
             Interval(g.PostX(0), g.PostX(raster.cols - 1)) + " and y in " +
             Interval(g.PostY(raster.rows - 1), g.PostY(0)) + " (m, the DEM's coordinates" +
             (raster.georef ? "" : "; the file has no georeferencing") + ")",
         "a terrain of " + ReadableText(t.size_x) + " x " + ReadableText(t.size_y) +
             " m centred on [" + ReadableText(o[0]) + ", " + ReadableText(o[1]) + "]" +
             (origin_item.present() ? "" : " (the DEM's centre)") + ": x in " +
             Interval(o[0] - hx, o[0] + hx) + ", y in " + Interval(o[1] - hy, o[1] + hy));
  }
  const PixelWindow window{static_cast<int64_t>(c0), static_cast<int64_t>(r0),
                           static_cast<int64_t>(c1 - c0) + 1, static_cast<int64_t>(r1 - r0) + 1};
  d.crop_col = window.col, d.crop_row = window.row;
  // The posts, and a copy of them for the median.
  RasterValues h = at_file([&] { return ReadRasterValues(raster, window, transform, 4.0); });

  // Where a post of the crop is, for messages.
  auto where = [&](Eigen::Index k) {
    const int64_t col = window.col + k % window.cols, row = window.row + k / window.cols;
    const double x = g.PostX(col), y = g.PostY(row);
    return "the DEM's pixel (column " + std::to_string(col) + ", row " + std::to_string(row) +
           ") at x, y = " + ReadableText(x) + ", " + ReadableText(y) + " m (the terrain's " +
           ReadableText(x - o[0]) + ", " + ReadableText(y - o[1]) + ")";
  };
  int64_t missing = 0;
  Eigen::Index first_missing = -1;
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    const float v = h.data()[k];
    if (std::isnan(v)) {
      if (missing++ == 0) first_missing = k;
    } else if (std::abs(v) > 1e5) {
      Fail(file_item.at, file_item.path,
           "heights within +-100 km under the terrain (a no-data value the file does not "
           "declare, or an ISIS special pixel, is neither)",
           ReadableText(v) + " m at " + where(k));
    }
  }
  if (missing > 0) {
    const Item nodata = b.Get("nodata");
    const Item& at = nodata.present() ? nodata : file_item;
    if (missing == h.size()) {
      Fail(at.at, at.path, "posts with data under the terrain",
           "only no-data posts in the crop of " + std::to_string(window.cols) + " x " +
               std::to_string(window.rows) + " posts of " + file);
    }
    if (!d.fill_nearest) {
      Fail(at.at, at.path,
           "no no-data posts under the terrain (or terrain.base.nodata: nearest to fill them)",
           std::to_string(missing) + " of the crop's " + std::to_string(h.size()) +
               " posts of " + file + ", the first at " + where(first_missing));
    }
    FillNearest(h);
    d.filled_posts = missing;
  }
  d.datum_height = 0.0;
  if (d.datum == DemDatum::kMin) {
    d.datum_height = h.minCoeff();
  } else if (d.datum == DemDatum::kMedian) {
    // The lower median: a post's own height, so that that post is exactly z = 0.
    std::vector<float> sorted(h.data(), h.data() + h.size());
    const auto middle = sorted.begin() + static_cast<std::ptrdiff_t>((sorted.size() - 1) / 2);
    std::nth_element(sorted.begin(), middle, sorted.end());
    d.datum_height = *middle;
  }
  auto posts = std::make_shared<sim::HeightPosts>();
  posts->west = g.PostX(window.col) - o[0];
  posts->north = g.PostY(window.row) - o[1];
  posts->dx = px;
  posts->dy = py;
  posts->heights = std::move(h);
  posts->datum = d.datum_height;
  t.posts = std::move(posts);
  dem = std::move(d);
}

void ReadTerrain(const MapView& root, sim::TerrainSpec& t, double& physics_resolution,
                 std::optional<bool>& wheel_contact, std::optional<DemBase>& dem) {
  const MapView m(root.Get("terrain"), {"size", "resolution", "physics_resolution",
                                        "wheel_contact", "base", "features"});
  if (const Item w = m.Get("wheel_contact"); w.present()) {
    wheel_contact = Choice(w, {"mujoco", "analytic"}) == "analytic";
  }
  t.resolution = Number(m.Get("resolution"), R(1e-3, 1, false, false, "m"), 0.05);
  physics_resolution = Number(m.Get("physics_resolution"),
                              NonNegative(1, "m, 0 = the terrain's resolution"),
                              kDefaultPhysicsResolution);
  const Item size_item = m.Get("size");
  const std::vector<double> size =
      Numbers(size_item, "[x, y]", {Positive(1e4, "m"), Positive(1e4, "m")},
              std::vector<double>{80.0, 80.0});
  t.size_x = size[0], t.size_y = size[1];
  double samples = 1;
  for (double s : size) {
    const double n = s / t.resolution;
    if (std::abs(n - std::round(n)) > 1e-6 * std::max(1.0, n) || std::round(n) < 2) {
      Fail(size_item.at, size_item.path,
           "a multiple of terrain.resolution = " + ReadableText(t.resolution) +
               " m on each axis, at least 2 samples",
           "[" + ReadableText(size[0]) + ", " + ReadableText(size[1]) + "]");
    }
    samples *= std::round(n);
  }
  if (samples > kMaxSamples) {
    Fail(size_item.at, size_item.path,
         "at most " + ReadableText(kMaxSamples) +
             " heightfield samples (size / resolution per axis)",
         ReadableText(std::round(size[0] / t.resolution)) + " x " +
             ReadableText(std::round(size[1] / t.resolution)) + " at resolution " +
             ReadableText(t.resolution) + " m");
  }

  const Item base_item = m.Get("base");
  const std::string base_what =
      "a mapping {type: flat}, {type: hills, ...} or {type: dem, file: ...}";
  const std::string base =
      Choice(RawGet(base_item, "type", base_what), {"flat", "hills", "dem"},
             base_item.present() ? std::nullopt : std::optional<std::string>("flat"));
  t.hills = base == "hills";
  t.posts = nullptr;
  dem.reset();
  if (t.hills) {
    const MapView b(base_item, {"type", "amplitude", "wavelength"}, "the keys of a hills base");
    t.hills_amplitude = Number(b.Get("amplitude"), NonNegative(1e2, "m"), 1.0);
    t.hills_wavelength = Number(b.Get("wavelength"), Positive(1e4, "m"), 25.0);
  } else if (base == "dem") {
    ReadDemBase(base_item, t, dem);
  } else {
    const MapView b(base_item, {"type"}, "the keys of a flat base");
  }

  const Item features = m.Get("features");
  t.features.clear();
  if (!features.present() || features.node->kind == Node::Kind::kNull) return;
  if (features.node->kind != Node::Kind::kSequence) {
    Fail(features.at, features.path, "a list of features", Found(*features.node));
  }
  const Extent extent{0.5 * t.size_x, 0.5 * t.size_y};
  for (size_t k = 0; k < features.node->items.size(); ++k) {
    const Item it = ItemAt(*features.node, k, features.path);
    t.features.push_back(ReadFeature(it, k, extent));
    for (size_t j = 0; j + 1 < t.features.size(); ++j) {
      if (t.features[j].name != t.features.back().name) continue;
      const Item name = RawGet(it, "name", "");
      Fail(name.at, name.path, "a name no other feature has (names label regions in results)",
           "'" + t.features[j].name + "', the name of terrain.features." + std::to_string(j));
    }
  }
  double rocks = 0;
  for (const sim::Feature& f : t.features) {
    if (f.type == sim::FeatureType::kRock) rocks += 1;
    if (f.type == sim::FeatureType::kRockField) rocks += sim::MostRocksOfField(f);
  }
  CheckMemory(features, "up to " + ReadableText(rocks) + " rocks", rocks * kBytesPerRock);
}

// A registered method's own section is a ParamBlock (rover/core/param_table.h): the same
// reading and validation as the structs of the standing sections.
const std::vector<ParamInfo>& SectionInfos(const ParamBlock& b, std::string_view) {
  return b.infos();
}
template <typename P>
const std::vector<ParamInfo>& SectionInfos(const P&, std::string_view section) {
  return ParamInfos(section);
}
bool SetParamValue(ParamBlock& b, std::string_view name, double v) { return b.Set(name, v); }
double ParamValue(const ParamBlock& b, std::string_view name) { return b.Get(name); }
using scenarios::ParamValue;
using scenarios::SetParamValue;

// One parameter section (map, pta, controller, a method's own) onto its struct. `derived`
// gives the defaults that follow another key (map.delta = rover.limits.obstacle_height); the
// others are the struct's own.
struct Derived {
  std::string_view name;
  double value;  // file units
};

template <typename P>
void ReadParams(const MapView& root, std::string_view section, P& p,
                const std::vector<Derived>& derived) {
  const std::vector<ParamInfo>& infos = SectionInfos(p, section);
  std::vector<std::string_view> names;
  for (const ParamInfo& i : infos) names.push_back(i.name);
  const MapView m(root.Get(section), names, "the parameters of " + std::string(section));
  for (const ParamInfo& i : infos) {
    const Item it = m.Get(i.name);
    if (!it.present()) {
      for (const Derived& d : derived) {
        if (d.name == i.name) SetParamValue(p, i.name, d.value);
      }
      continue;
    }
    const Range r{i.lo, i.hi, i.lo_open, i.hi_open, std::string(i.unit)};
    SetParamValue(p, i.name, Number(it, r, std::nullopt, i.integer));
  }
}

// The structs' own Validate() adds the limits between parameters; its message names the
// parameter ("RoughnessParams.omega = 0.002 m^2 is out of range: expected ..."), which is
// reported at that key (or at the section, when the value is a default).
template <typename P>
void ValidateSection(const MapView& root, std::string_view section, const P& p) {
  try {
    p.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    const MapView m = MapView::Checked(root.Get(section));
    const size_t dot = msg.find('.'), eq = msg.find(" = ");
    const size_t expected = msg.find("expected ");
    if (dot == std::string::npos || eq == std::string::npos || expected == std::string::npos ||
        dot > eq) {
      Fail(m.item().at, std::string(section), "valid parameters", msg);
    }
    const std::string name = msg.substr(dot + 1, eq - dot - 1);
    const Item it = m.Get(name);
    std::string found =
        it.present() ? it.node->text : ReadableText(ParamValue(p, name)) + " (the default)";
    Fail(it.at, it.path, msg.substr(expected + 9), found);
  }
}

Scenario Build(Node& root, const std::string& source) {
  const Origin root_origin = root.origin;
  const std::string scenario_what = "a scenario (a mapping starting with version: 1)";
  if (root.kind != Node::Kind::kMap) {
    Fail(root_origin, "", scenario_what,
         root.kind == Node::Kind::kNull ? "an empty document" : Found(root));
  }
  const Item doc{&root, "", root_origin};
  Scenario s;
  // The version first: a file of another version is reported as such, not by its keys.
  const Item version = RawGet(doc, "version", scenario_what);
  if (!version.present()) FailMissing(version, "version: 1, the format version");
  const std::optional<double> v = ParseNumber(*version.node);
  if (!v || *v != kFormatVersion) {
    Fail(version.at, version.path,
         std::to_string(kFormatVersion) + " (the only format version this build reads)",
         Found(*version.node));
  }
  s.version = kFormatVersion;

  std::vector<std::string_view> keys = {"version", "name",  "description", "seed",
                                         "terrain", "rover", "mission",     "lidar",
                                         "localization", "map", "pta", "controller"};
  const std::vector<const MethodInfo*> own_sections = MethodsWithOwnSection();
  for (const MethodInfo* method : own_sections) keys.push_back(method->section);
  const MapView m(doc, keys);
  const std::string stem = fs::path(source).stem().string();
  s.name = String(m.Get("name"), kNameRule, stem);
  if (!ValidName(s.name)) {
    Fail(m.Get("name").at, "name",
         std::string(kNameRule) + (m.Has("name") ? "" : " (the default is the file's name)"),
         "'" + s.name + "'");
  }
  s.description = String(m.Get("description"), "a string", std::string());
  {
    const Item seed = m.Get("seed");
    const std::string expected = "an integer in [0, 18446744073709551615]";
    if (seed.present()) {
      const Node& n = *seed.node;
      uint64_t value = 0;
      bool ok = false;
      if (n.kind == Node::Kind::kScalar && n.plain) {
        const std::string_view t = n.text;
        const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
        ok = ec == std::errc() && ptr == t.data() + t.size();
        if (!ok && IsNumber(n)) {  // 7.0, 1e3: integral values below 2^53 are exact
          const double d = *ParseNumber(n);
          ok = std::isfinite(d) && d >= 0 && d <= 9007199254740992.0 && d == std::floor(d);
          value = ok ? static_cast<uint64_t>(d) : 0;
        }
      }
      if (!ok) Fail(seed.at, seed.path, expected, Found(n));
      s.seed = value;
    }
  }

  ReadTerrain(m, s.terrain, s.physics_resolution, s.wheel_contact, s.dem);
  const Extent extent{0.5 * s.terrain.size_x, 0.5 * s.terrain.size_y};

  {
    const MapView r(m.Get("rover"), {"start", "max_speed", "limits"});
    const Item start = r.Get("start");
    const std::vector<double> p =
        Numbers(start, "[x, y, yaw]", {Finite("m"), Finite("m"), R(-360, 360, false, false, "deg")},
                std::vector<double>{0.0, 0.0, 0.0});
    CheckInside(start, p[0], p[1], extent, "a start");
    s.rover.start_x = p[0], s.rover.start_y = p[1];
    s.rover.start_yaw = RadiansFromDegrees(p[2]);
    s.rover.max_speed = Number(r.Get("max_speed"), Positive(10, "m/s"), 3.0);
    const MapView l(r.Get("limits"), {"roll", "pitch", "obstacle_height"});
    s.rover.roll_limit = RadiansFromDegrees(Number(l.Get("roll"), Positive(90, "deg"), 30.0));
    s.rover.pitch_limit = RadiansFromDegrees(Number(l.Get("pitch"), Positive(90, "deg"), 30.0));
    s.rover.obstacle_height = Number(l.Get("obstacle_height"), Positive(10, "m"), 0.3);
  }

  {
    const Item mission = m.Get("mission");
    if (!mission.present()) FailMissing(mission, "a mapping with waypoints");
    const MapView ms(mission, {"waypoints", "goal_radius", "timeout"});
    const Item w = ms.Get("waypoints");
    const std::string expected = "a non-empty list of [x, y] points (m)";
    if (!w.present()) FailMissing(w, expected);
    if (w.node->kind != Node::Kind::kSequence || w.node->items.empty() ||
        w.node->items.size() > kMaxWaypoints) {
      Fail(w.at, w.path, expected + ", at most " + std::to_string(kMaxWaypoints), Found(*w.node));
    }
    for (size_t k = 0; k < w.node->items.size(); ++k) {
      const Item p = ItemAt(*w.node, k, w.path);
      const std::vector<double> xy = Numbers(p, "[x, y]", {Finite("m"), Finite("m")});
      CheckInside(p, xy[0], xy[1], extent, "a point");
      s.mission.waypoints.push_back({xy[0], xy[1]});
    }
    s.mission.goal_radius = Number(ms.Get("goal_radius"), Positive(1e2, "m"), 1.5);
    s.mission.timeout = Number(ms.Get("timeout"), Positive(86400, "s"), 120.0);
  }

  {
    const MapView l(m.Get("lidar"), {"model", "rate_hz", "max_range", "range_noise"});
    Choice(l.Get("model"), {"hdl32e"}, "hdl32e");
    s.lidar.model = LidarModel::kHdl32e;
    s.lidar.rate_hz = Number(l.Get("rate_hz"), R(5, 20, false, false, "Hz"), 10.0);
    s.lidar.max_range = Number(l.Get("max_range"), Positive(200, "m"), 70.0);
    s.lidar.range_noise = Number(l.Get("range_noise"), NonNegative(1, "m"), 0.02);
  }

  {
    const MapView l(m.Get("localization"),
                    {"position_drift", "heading_drift", "position_noise", "attitude_noise"});
    LocalizationConfig& c = s.localization;
    c.position_drift = Number(l.Get("position_drift"), NonNegative(0.5, "m per m"), 0.0);
    c.heading_drift =
        RadiansFromDegrees(Number(l.Get("heading_drift"), NonNegative(5, "deg per m"), 0.0));
    c.position_noise = Number(l.Get("position_noise"), NonNegative(1, "m"), 0.0);
    c.attitude_noise =
        RadiansFromDegrees(Number(l.Get("attitude_noise"), NonNegative(10, "deg"), 0.0));
  }

  // The maps judge terrain against the rover's own limits unless told otherwise.
  const double roll_deg = DegreesFromRadians(s.rover.roll_limit);
  const double pitch_deg = DegreesFromRadians(s.rover.pitch_limit);
  ReadParams(
      m, "map", s.map,
      {{"roll_limit", roll_deg}, {"pitch_limit", pitch_deg}, {"delta", s.rover.obstacle_height}});
  ReadParams(m, "pta", s.pta,
             {{"cell_size", s.map.cell_size},
              {"delta", s.rover.obstacle_height},
              {"scan_period", 1.0 / s.lidar.rate_hz}});
  ReadParams(m, "controller", s.controller, {{"v_max", s.rover.max_speed}});
  ValidateSection(m, "map", s.map);
  ValidateSection(m, "pta", s.pta);
  if (s.pta.cell_size != s.map.cell_size) {
    // Every method's speed map, the ground truth and the pictures share map.cell_size's grid.
    const Item it = MapView::Checked(m.Get("pta")).Get("cell_size");
    Fail(it.at, it.path,
         ReadableText(s.map.cell_size) + " (map.cell_size: every map shares one grid)",
         it.node->text);
  }
  {
    RoverLimits limits;
    limits.obstacle_height = s.rover.obstacle_height;
    limits.roll_limit = s.rover.roll_limit;
    limits.pitch_limit = s.rover.pitch_limit;
    limits.scan_period = 1.0 / s.lidar.rate_hz;
    limits.cell_size = s.map.cell_size;
    for (const MethodInfo* method : own_sections) {
      ParamValues values = method->default_params(limits);
      ReadParams(m, method->section, *values, {});
      ValidateSection(m, method->section, *values);
      s.method_params[method->section] = std::move(values);
    }
  }
  {
    const MapView c = MapView::Checked(m.Get("controller"));
    const Item v_max = c.Get("v_max");
    if (s.controller.v_max > s.rover.max_speed) {
      Fail(
          v_max.at, v_max.path,
          "a number in (0, " + ReadableText(s.rover.max_speed) + "] (m/s, at most rover.max_speed)",
          v_max.node->text);
    }
  }
  ValidateSection(m, "controller", s.controller);
  {
    const Item size = MapView::Checked(m.Get("terrain")).Get("size");
    const double samples =
        std::round(s.terrain.size_x / s.terrain.resolution) *
        std::round(s.terrain.size_y / s.terrain.resolution);
    const double cells = std::ceil(s.terrain.size_x / s.map.cell_size) *
                         std::ceil(s.terrain.size_y / s.map.cell_size);
    CheckMemory(size,
                ReadableText(samples) + " heightfield samples and " + ReadableText(cells) + " map cells of " +
                    ReadableText(s.map.cell_size) + " m",
                samples * kBytesPerSample + cells * kBytesPerMapCell);
  }
  return s;
}

Scenario Parse(std::string_view text, const std::string& source, const std::vector<Setting>& sets,
               std::optional<uint64_t> seed_override) {
  const auto src = std::make_shared<const std::string>(source);
  if (const std::optional<TextPosition> bad = FindInvalidUtf8(text)) {
    Fail({src, bad->line, bad->column}, "", "text in UTF-8", "a byte that is not");
  }
  FirstYamlDocument doc;
  try {
    doc = LoadFirstYamlDocument(std::string(text));
  } catch (const YAML::Exception& e) {
    const Origin at{src, e.mark.line, e.mark.column};
    Fail(at, "", "valid YAML", "a syntax error (" + e.msg + ")");
  }
  Node root;
  root.origin = {src, 0, 0};
  if (doc.more) Fail({src, doc.more_line, doc.more_column}, "", "one YAML document", "a second one");
  if (!doc.empty) root = FromYaml(doc.node, src, /*positions=*/true);
  if (root.kind == Node::Kind::kNull) root.origin = {src, 0, 0};
  for (const Setting& set : sets) ApplySet(root, set);
  Scenario s = Build(root, source);
  if (seed_override) s.seed = *seed_override;
  s.terrain.seed = s.seed;
  return s;
}

// ---- Expansion -------------------------------------------------------------------------------

ordered_json Pair(double a, double b) { return ordered_json::array({a, b}); }

template <typename P>
ordered_json Section(const P& p, std::string_view section) {
  ordered_json j = ordered_json::object();
  for (const ParamInfo& i : SectionInfos(p, section)) {
    const double v = ParamValue(p, i.name);
    if (i.integer) {
      j[std::string(i.name)] = static_cast<int>(v);
    } else {
      j[std::string(i.name)] = v;
    }
  }
  return j;
}

ordered_json Expanded(const Scenario& s) {
  ordered_json j;
  j["version"] = s.version;
  j["name"] = s.name;
  j["description"] = s.description;
  j["seed"] = s.seed;
  const sim::TerrainSpec& t = s.terrain;
  ordered_json terrain;
  terrain["size"] = Pair(t.size_x, t.size_y);
  terrain["resolution"] = t.resolution;
  terrain["physics_resolution"] = s.physics_resolution;
  if (s.wheel_contact) terrain["wheel_contact"] = *s.wheel_contact ? "analytic" : "mujoco";
  if (s.dem) {
    const DemBase& d = *s.dem;
    ordered_json b{{"type", "dem"},
                   {"file", d.file.string()},
                   {"origin", Pair(d.origin_x, d.origin_y)},
                   {"datum", DemDatumName(d.datum)},
                   {"nodata", d.fill_nearest ? "nearest" : "error"}};
    if (d.resolution) b["resolution"] = *d.resolution;
    if (d.z_scale) b["z_scale"] = *d.z_scale;
    if (d.z_offset) b["z_offset"] = *d.z_offset;
    b["bytes"] = d.bytes;
    b["sha256"] = d.sha256;
    terrain["base"] = b;
  } else {
    terrain["base"] = t.hills ? ordered_json{{"type", "hills"},
                                             {"amplitude", t.hills_amplitude},
                                             {"wavelength", t.hills_wavelength}}
                              : ordered_json{{"type", "flat"}};
  }
  ordered_json features = ordered_json::array();
  using T = sim::FeatureType;
  for (const sim::Feature& f : t.features) {
    ordered_json o;
    o["type"] = FeatureTypeName(f.type);
    o["name"] = f.name;
    o["center"] = Pair(f.center_x, f.center_y);
    switch (f.type) {
      case T::kHill:
        o["radius"] = f.radius;
        o["height"] = f.height;
        break;
      case T::kCrater:
        o["radius"] = f.radius;
        o["depth"] = f.depth;
        o["rim_height"] = f.rim_height;
        break;
      case T::kBumps:
        o["size"] = Pair(f.size_x, f.size_y);
        o["height"] = f.height;
        o["wavelength"] = f.wavelength;
        break;
      case T::kRoughSlope:
        o["size"] = Pair(f.size_x, f.size_y);
        o["slope"] = f.slope_deg;
        o["roughness"] = f.roughness;
        o["yaw"] = f.yaw_deg;
        break;
      case T::kStep:
        o["size"] = Pair(f.size_x, f.size_y);
        o["height"] = f.height;
        o["yaw"] = f.yaw_deg;
        break;
      case T::kRock:
        o["size"] = ordered_json::array({f.size_x, f.size_y, f.height});
        o["yaw"] = f.yaw_deg;
        o["shape"] = f.shape == sim::RockShape::kBox ? "box" : "ellipsoid";
        break;
      case T::kRockField:
        o["radius"] = f.radius;
        o["k"] = f.k;
        o["min_diameter"] = f.min_diameter;
        o["max_diameter"] = f.max_diameter;
        break;
    }
    features.push_back(o);
  }
  terrain["features"] = features;
  j["terrain"] = terrain;
  j["rover"] = {{"start", ordered_json::array({s.rover.start_x, s.rover.start_y,
                                               DegreesFromRadians(s.rover.start_yaw)})},
                {"max_speed", s.rover.max_speed},
                {"limits",
                 {{"roll", DegreesFromRadians(s.rover.roll_limit)},
                  {"pitch", DegreesFromRadians(s.rover.pitch_limit)},
                  {"obstacle_height", s.rover.obstacle_height}}}};
  ordered_json waypoints = ordered_json::array();
  for (const Waypoint& w : s.mission.waypoints) waypoints.push_back(Pair(w.x, w.y));
  j["mission"] = {{"waypoints", waypoints},
                  {"goal_radius", s.mission.goal_radius},
                  {"timeout", s.mission.timeout}};
  j["lidar"] = {{"model", LidarModelName(s.lidar.model)},
                {"rate_hz", s.lidar.rate_hz},
                {"max_range", s.lidar.max_range},
                {"range_noise", s.lidar.range_noise}};
  j["localization"] = {{"position_drift", s.localization.position_drift},
                       {"heading_drift", DegreesFromRadians(s.localization.heading_drift)},
                       {"position_noise", s.localization.position_noise},
                       {"attitude_noise", DegreesFromRadians(s.localization.attitude_noise)}};
  j["map"] = Section(s.map, "map");
  j["pta"] = Section(s.pta, "pta");
  j["controller"] = Section(s.controller, "controller");
  for (const auto& [section, values] : s.method_params) j[section] = Section(*values, section);
  return j;
}

// A string that any YAML reader takes as that string without quotes.
bool PlainSafe(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  static const char* const kReserved[] = {"true", "false", "null", "yes",   "no",   "on",  "off",
                                          "y",    "n",     "True", "False", "Null", "Yes", "No",
                                          "On",   "Off",   "TRUE", "FALSE", "NULL", "YES", "NO",
                                          "ON",   "OFF",   "Y",    "N"};
  for (const char* r : kReserved) {
    if (s == r) return false;
  }
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

std::string Scalar(const ordered_json& v) {
  if (v.is_string() && PlainSafe(v.get<std::string>())) return v.get<std::string>();
  return v.dump();  // numbers round-trip; a JSON string is a YAML double-quoted scalar
}

std::string Flow(const ordered_json& v) {
  if (v.is_array()) {
    std::string s = "[";
    for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + Flow(v[k]);
    return s + "]";
  }
  if (v.is_object()) {
    std::string s = "{";
    bool first = true;
    for (const auto& [key, value] : v.items()) {
      s += (first ? "" : ", ") + key + ": " + Flow(value);
      first = false;
    }
    return s + "}";
  }
  return Scalar(v);
}

void Block(const ordered_json& map, int indent, std::string& out) {
  const std::string pad(static_cast<size_t>(indent), ' ');
  for (const auto& [key, value] : map.items()) {
    const bool list_of_maps = value.is_array() && !value.empty() && value[0].is_object();
    if (value.is_object() && !value.empty()) {
      out += pad + key + ":\n";
      Block(value, indent + 2, out);
    } else if (list_of_maps) {
      out += pad + key + ":\n";
      for (const ordered_json& item : value) out += pad + "  - " + Flow(item) + "\n";
    } else {
      out += pad + key + ": " + Flow(value) + "\n";
    }
  }
}

bool SameFeature(const sim::Feature& a, const sim::Feature& b) {
  return a.type == b.type && a.name == b.name && a.center_x == b.center_x &&
         a.center_y == b.center_y && a.radius == b.radius && a.height == b.height &&
         a.depth == b.depth && a.rim_height == b.rim_height && a.size_x == b.size_x &&
         a.size_y == b.size_y && a.wavelength == b.wavelength && a.slope_deg == b.slope_deg &&
         a.roughness == b.roughness && a.yaw_deg == b.yaw_deg && a.k == b.k &&
         a.min_diameter == b.min_diameter && a.max_diameter == b.max_diameter && a.shape == b.shape;
}

bool SamePosts(const sim::HeightPosts* a, const sim::HeightPosts* b) {
  if (a == nullptr || b == nullptr) return a == b;
  return a->west == b->west && a->north == b->north && a->dx == b->dx && a->dy == b->dy &&
         a->datum == b->datum && a->heights.rows() == b->heights.rows() &&
         a->heights.cols() == b->heights.cols() &&
         (a->heights.array() == b->heights.array()).all();
}

bool SameDem(const std::optional<DemBase>& a, const std::optional<DemBase>& b) {
  if (!a || !b) return a.has_value() == b.has_value();
  return a->file == b->file && a->origin_x == b->origin_x && a->origin_y == b->origin_y &&
         a->datum == b->datum && a->fill_nearest == b->fill_nearest &&
         a->resolution == b->resolution && a->z_scale == b->z_scale &&
         a->z_offset == b->z_offset && a->bytes == b->bytes && a->sha256 == b->sha256;
}

bool SameTerrain(const sim::TerrainSpec& a, const sim::TerrainSpec& b) {
  if (!(a.size_x == b.size_x && a.size_y == b.size_y && a.resolution == b.resolution &&
        a.hills == b.hills && a.hills_amplitude == b.hills_amplitude &&
        a.hills_wavelength == b.hills_wavelength && a.seed == b.seed &&
        a.features.size() == b.features.size() && SamePosts(a.posts.get(), b.posts.get()))) {
    return false;
  }
  for (size_t k = 0; k < a.features.size(); ++k) {
    if (!SameFeature(a.features[k], b.features[k])) return false;
  }
  return true;
}

}  // namespace

bool operator==(const Scenario& a, const Scenario& b) {
  const RoverConfig &ra = a.rover, &rb = b.rover;
  const MissionConfig &ma = a.mission, &mb = b.mission;
  if (ma.waypoints.size() != mb.waypoints.size()) return false;
  for (size_t k = 0; k < ma.waypoints.size(); ++k) {
    if (ma.waypoints[k].x != mb.waypoints[k].x || ma.waypoints[k].y != mb.waypoints[k].y) {
      return false;
    }
  }
  return a.version == b.version && a.name == b.name && a.description == b.description &&
         a.seed == b.seed && SameTerrain(a.terrain, b.terrain) && SameDem(a.dem, b.dem) &&
         a.physics_resolution == b.physics_resolution && a.wheel_contact == b.wheel_contact &&
         ra.start_x == rb.start_x &&
         ra.start_y == rb.start_y && ra.start_yaw == rb.start_yaw && ra.max_speed == rb.max_speed &&
         ra.roll_limit == rb.roll_limit && ra.pitch_limit == rb.pitch_limit &&
         ra.obstacle_height == rb.obstacle_height && ma.goal_radius == mb.goal_radius &&
         ma.timeout == mb.timeout && a.lidar.model == b.lidar.model &&
         a.lidar.rate_hz == b.lidar.rate_hz && a.lidar.max_range == b.lidar.max_range &&
         a.lidar.range_noise == b.lidar.range_noise &&
         a.localization.position_drift == b.localization.position_drift &&
         a.localization.heading_drift == b.localization.heading_drift &&
         a.localization.position_noise == b.localization.position_noise &&
         a.localization.attitude_noise == b.localization.attitude_noise &&
         SameParams(a.map, b.map) &&
         SameParams(a.pta, b.pta) && SameParams(a.controller, b.controller) &&
         a.method_params == b.method_params;
}

Scenario LoadScenario(const fs::path& file, const std::vector<Setting>& sets,
                      std::optional<uint64_t> seed_override) {
  const std::string source = file.string();
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  std::string problem;
  if (!fs::exists(status)) {
    problem = "no such file";
  } else if (fs::is_directory(status)) {
    problem = "a directory";
  }
  std::string text;
  if (problem.empty()) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (!in) problem = "a file that cannot be read";
    text = buffer.str();
  }
  if (!problem.empty()) {
    throw ScenarioError(source + ": expected a readable scenario file (YAML), found " + problem,
                        source, 0, 0, "");
  }
  return Parse(text, source, sets, seed_override);
}

Scenario ParseScenario(std::string_view yaml, const std::string& source,
                       const std::vector<Setting>& sets, std::optional<uint64_t> seed_override) {
  return Parse(yaml, source, sets, seed_override);
}

nlohmann::json ExpandedJson(const Scenario& scenario) {
  // ordered_json keeps the documentation order for ExpandedYaml; the API's type is json.
  return nlohmann::json::parse(Expanded(scenario).dump());
}

std::string ExpandedYaml(const Scenario& scenario) {
  std::string out = "# The fully expanded scenario: every key with its effective value.\n";
  Block(Expanded(scenario), 0, out);
  return out;
}

std::string_view FeatureTypeName(sim::FeatureType type) {
  return kFeatureNames[static_cast<size_t>(type)];
}

std::string_view DemDatumName(DemDatum datum) {
  return kDatumNames[static_cast<size_t>(datum)];
}

std::string_view LidarModelName(LidarModel model) {
  switch (model) {
    case LidarModel::kHdl32e:
      return "hdl32e";
  }
  return "?";
}

}  // namespace rover::scenarios
