#include "rover/bench/cli/merge_command.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <tuple>

#include "rover/bench/common/input_error.h"
#include "rover/bench/common/output_dir.h"
#include "rover/bench/report/html_report.h"
#include "rover/bench/score/summary.h"

namespace rover::bench {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// One run found in an input.
struct FoundRun {
  size_t input = 0;  // index into the inputs
  fs::path run_dir;  // relative to the input: <world>/<method>
  fs::path file;     // the input's run.json
  json run;
};

// The run.json files of an input: those its summary.json lists, else every one under it.
std::vector<fs::path> RunFilesOf(const fs::path& input, bool quiet) {
  if (!fs::is_directory(input)) {
    throw InputError("merge: " + input.string() +
                     ": expected a directory (the --out of a suite or of one of its shards)");
  }
  std::vector<fs::path> files;
  const fs::path summary_file = input / "summary.json";
  if (fs::exists(summary_file)) {
    const json summary = ReadSummary(summary_file);
    for (size_t k = 0; k < summary["runs"].size(); ++k) {
      const json& run = summary["runs"][k];
      if (!run.contains("dir") || !run["dir"].is_string()) {
        throw InputError(summary_file.string() + ": runs[" + std::to_string(k) +
                         "].dir: expected the run's directory (a string)");
      }
      files.push_back(input / run["dir"].get<std::string>() / "run.json");
    }
    return files;
  }
  for (auto it = fs::recursive_directory_iterator(input); it != fs::end(it); ++it) {
    if (it->is_directory() && StagedOutput::IsStagingFolder(it->path())) {
      it.disable_recursion_pending();
    } else if (it->is_regular_file() && it->path().filename() == "run.json") {
      files.push_back(it->path());
    }
  }
  if (files.empty()) {
    throw InputError("merge: " + input.string() + ": no summary.json and no run.json under it");
  }
  std::sort(files.begin(), files.end());
  if (!quiet) {
    std::cerr << "merge: " << input.string() << " has no summary.json (an unfinished shard?): "
              << "taking the " << files.size() << " run.json files under it\n";
  }
  return files;
}

std::string RunKey(const json& run) {
  return run["scenario"].get<std::string>() + "/" + run["method"].get<std::string>() + "/" +
         std::to_string(run["seed"].get<uint64_t>());
}

// The runs in the order of an unsharded suite: by suite_index when every run has one, else by
// (scenario, seed, method), scenarios and methods ranked by first appearance.
void SortRuns(std::vector<FoundRun>& runs) {
  const bool indexed = std::all_of(runs.begin(), runs.end(), [](const FoundRun& r) {
    return r.run.contains("suite_index") && r.run["suite_index"].is_number_unsigned();
  });
  if (indexed) {
    std::stable_sort(runs.begin(), runs.end(), [](const FoundRun& a, const FoundRun& b) {
      return a.run["suite_index"].get<uint64_t>() < b.run["suite_index"].get<uint64_t>();
    });
    for (size_t k = 1; k < runs.size(); ++k) {
      if (runs[k].run["suite_index"] == runs[k - 1].run["suite_index"]) {
        throw InputError("merge: " + runs[k - 1].file.string() + " and " +
                         runs[k].file.string() + " are both suite_index " +
                         runs[k].run["suite_index"].dump() +
                         ": the inputs are not shards of one suite file");
      }
    }
    return;
  }
  std::map<std::string, size_t> scenario_rank, method_rank;
  for (const FoundRun& r : runs) {
    scenario_rank.emplace(r.run["scenario"].get<std::string>(), scenario_rank.size());
    method_rank.emplace(r.run["method"].get<std::string>(), method_rank.size());
  }
  const auto key = [&](const FoundRun& r) {
    return std::make_tuple(scenario_rank.at(r.run["scenario"].get<std::string>()),
                           r.run["seed"].get<uint64_t>(),
                           method_rank.at(r.run["method"].get<std::string>()));
  };
  std::stable_sort(runs.begin(), runs.end(),
                   [&](const FoundRun& a, const FoundRun& b) { return key(a) < key(b); });
}

// `to` as a hard link to `from`, or a copy where the file system cannot link.
void LinkOrCopy(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

}  // namespace

int RunMerge(const MergeOptions& options) {
  MergeOptions o = options;
  if (o.inputs.empty()) throw InputError("merge: expected one or more input directories");
  if (o.out.empty()) throw InputError("merge: --out DIR is required");
  const fs::path out_canonical = fs::weakly_canonical(fs::absolute(o.out));
  std::map<fs::path, fs::path> given;  // canonical -> as given
  for (fs::path& input : o.inputs) {
    input = input.lexically_normal();  // out/shard1/ as out/shard1
    if (input.has_relative_path() && input.filename().empty()) input = input.parent_path();
    const fs::path canonical = fs::weakly_canonical(fs::absolute(input));
    if (canonical == out_canonical) {
      throw InputError("merge: --out " + o.out.string() + " is also an input");
    }
    const auto [first, fresh] = given.emplace(canonical, input);
    if (!fresh) {
      throw InputError("merge: " + input.string() + " is given twice (as " +
                       first->second.string() + ")");
    }
  }

  std::vector<FoundRun> runs;
  std::map<std::string, fs::path> file_of_key;  // scenario/method/seed -> its run.json
  std::map<fs::path, size_t> input_of_world;    // world directory -> the input that has it
  for (size_t i = 0; i < o.inputs.size(); ++i) {
    const fs::path& input = o.inputs[i];
    for (const fs::path& file : RunFilesOf(input, o.quiet)) {
      FoundRun r{i, file.parent_path().lexically_relative(input).lexically_normal(), file,
                 ReadRunFile(file)};
      const fs::path world = r.run_dir.parent_path();
      if (std::distance(r.run_dir.begin(), r.run_dir.end()) != 2 || world.empty() ||
          *r.run_dir.begin() == "..") {
        throw InputError("merge: " + file.string() + ": expected a run directory " +
                         "<scenario>-seed<N>/<method> inside " + input.string() +
                         " (merge joins the outputs of `suite`, not of `run`)");
      }
      const auto [known, fresh] = file_of_key.emplace(RunKey(r.run), file);
      if (!fresh) {
        throw InputError("merge: run " + known->first + " is in two places: " +
                         known->second.string() + " and " + file.string());
      }
      const auto [owner, new_world] = input_of_world.emplace(world, i);
      if (!new_world && owner->second != i) {
        throw InputError("merge: world " + world.string() + " is in two inputs: " +
                         (o.inputs[owner->second] / world).string() + " and " +
                         (input / world).string());
      }
      runs.push_back(std::move(r));
    }
  }
  SortRuns(runs);

  // Every file of every world directory, the run.json files last, then the summary.
  StagedOutput out(o.out);
  std::vector<fs::path> worlds;
  for (const FoundRun& r : runs) {
    const fs::path world = r.run_dir.parent_path();
    if (std::find(worlds.begin(), worlds.end(), world) == worlds.end()) worlds.push_back(world);
  }
  std::vector<std::pair<fs::path, fs::path>> last;  // (from, relative to --out)
  for (const fs::path& world : worlds) {
    const fs::path from = o.inputs[input_of_world.at(world)] / world;
    for (auto it = fs::recursive_directory_iterator(from); it != fs::end(it); ++it) {
      if (it->is_directory() && StagedOutput::IsStagingFolder(it->path())) {
        it.disable_recursion_pending();
        continue;
      }
      if (!it->is_regular_file()) continue;
      const fs::path rel = world / it->path().lexically_relative(from);
      if (rel.filename() == "run.json") {
        last.emplace_back(it->path(), rel);
      } else {
        LinkOrCopy(it->path(), out.Path(rel));
      }
    }
  }
  for (const auto& [from, rel] : last) LinkOrCopy(from, out.Path(rel));
  std::vector<fs::path> run_files;
  for (const FoundRun& r : runs) run_files.push_back(out.StagedPath(r.run_dir / "run.json"));
  const json summary = SummaryFromRunFiles(run_files, out.StagedPath(""));
  WriteSummary(out.Path("summary.json"), summary);
  WriteSummaryMarkdown(out.Path("summary.md"), summary);
  if (!o.no_report) {
    WriteHtmlReport(out.Path("index.html"), summary, out.StagedPath(""), ReportTitle(o.out),
                    (o.out / "summary.json").string());
  }
  out.Commit();
  if (!o.quiet) {
    std::cerr << "merge: " << runs.size() << " runs in " << worlds.size() << " worlds from "
              << o.inputs.size() << " inputs into " << o.out.string() << "\n";
    std::cout << SummaryMarkdown(summary);
  }
  return 0;
}

}  // namespace rover::bench
