#include "rover/bench/common/suite_file.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

#include "rover/bench/common/input_error.h"
#include "rover/scenarios/yaml_limits.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;

std::string Place(const std::string& source, const YAML::Mark& mark) {
  return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

}  // namespace

std::vector<SuiteEntry> ParseSuite(std::string_view yaml, const std::string& source,
                                   const fs::path& base) {
  if (const auto bad = scenarios::FindInvalidUtf8(yaml)) {
    throw InputError(source + ":" + std::to_string(bad->line + 1) + ":" +
                     std::to_string(bad->column + 1) +
                     ": expected text in UTF-8, found a byte that is not");
  }
  YAML::Node doc;
  try {
    doc = scenarios::LoadFirstYamlDocument(std::string(yaml)).node;
  } catch (const YAML::Exception& e) {
    throw InputError(Place(source, e.mark) + ": " + e.msg);
  }
  if (const auto breach = scenarios::FindYamlLimitBreach(doc)) {
    throw InputError(source + ":" + std::to_string(breach->line + 1) + ":" +
                     std::to_string(breach->column + 1) + ": expected " + breach->expected +
                     ", found " + breach->found);
  }
  auto fail = [&](const YAML::Node& n, const std::string& key, const std::string& expected) {
    throw InputError(Place(source, n.Mark()) + ": " + key + ": expected " + expected);
  };
  // The keys of a mapping, each once and each one of `known`.
  auto check_keys = [&](const YAML::Node& map, const std::string& prefix,
                        const std::set<std::string>& known, const std::string& expected) {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.as<std::string>();
      if (!known.empty() && known.count(key) == 0) fail(kv.first, prefix + key, expected);
      if (!seen.insert(key).second) {
        fail(kv.first, prefix + key, "each key once in a mapping, found a second " + key);
      }
    }
  };
  std::vector<SuiteEntry> entries;
  // A node of the wrong kind where a scalar is read (a list as a version, a mapping as a
  // method) surfaces as a YAML exception: bad input, named by its place.
  try {
    if (!doc.IsMap()) fail(doc, "suite", "a mapping with `runs`");
    check_keys(doc, "", {"version", "name", "description", "runs"},
               "one of version, name, description, runs");
    if (doc["version"] && doc["version"].as<std::string>() != "1") {
      fail(doc["version"], "version", "1");
    }
    const YAML::Node runs_node = doc["runs"];
    if (!runs_node || !runs_node.IsSequence() || runs_node.size() == 0) {
      fail(runs_node ? runs_node : doc, "runs", "a non-empty list of {scenario, methods, seeds}");
    }
    for (size_t k = 0; k < runs_node.size(); ++k) {
      const YAML::Node e = runs_node[k];
      SuiteEntry entry;
      entry.key = "runs." + std::to_string(k);
      entry.place = Place(source, e.Mark()) + ": " + entry.key;
      const std::string& where = entry.key;
      if (!e.IsMap()) fail(e, where, "a mapping {scenario, methods, seeds, set}");
      check_keys(e, where + ".", {"scenario", "methods", "seeds", "set"},
                 "one of scenario, methods, seeds, set");
      if (!e["scenario"] || !e["scenario"].IsScalar()) {
        fail(e, where + ".scenario", "a scenario file, relative to the suite file");
      }
      entry.scenario = base / e["scenario"].as<std::string>();
      if (const YAML::Node m = e["methods"]) {
        if (m.IsScalar()) {
          entry.methods = m.as<std::string>();
        } else if (m.IsSequence()) {
          entry.methods.clear();
          for (const YAML::Node& x : m) {
            entry.methods += (entry.methods.empty() ? "" : ",") + x.as<std::string>();
          }
        } else {
          fail(m, where + ".methods", "a method, a list of methods or all");
        }
      }
      if (const YAML::Node set = e["set"]) {
        if (!set.IsMap()) fail(set, where + ".set", "a mapping of dotted keys to values");
        check_keys(set, where + ".set.", {}, "");
        for (const auto& kv : set) {
          YAML::Emitter em;
          em << YAML::Flow << kv.second;
          entry.sets.emplace_back(kv.first.as<std::string>(), em.c_str());
        }
      }
      if (const YAML::Node sn = e["seeds"]) {
        if (!sn.IsSequence() || sn.size() == 0) fail(sn, where + ".seeds", "a list of integers");
        for (const YAML::Node& x : sn) {
          try {
            entry.seeds.emplace_back(x.as<uint64_t>());
          } catch (const YAML::Exception&) {
            fail(x, where + ".seeds", "an integer >= 0");
          }
        }
      } else {
        entry.seeds.emplace_back(std::nullopt);
      }
      entries.push_back(std::move(entry));
    }
  } catch (const YAML::Exception& e) {
    throw InputError(Place(source, e.mark) + ": expected a suite of version 1 " +
                     "(runs of {scenario, methods, seeds, set}): " + e.msg);
  }
  return entries;
}

std::vector<SuiteEntry> ReadSuite(const fs::path& file) {
  std::error_code ec;
  std::ifstream in(file, std::ios::binary);
  if (fs::is_directory(file, ec) || !in) {
    throw InputError(file.string() + ": cannot read the suite file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParseSuite(text.str(), file.string(), file.parent_path());
}

}  // namespace rover::bench
