#!/usr/bin/env python3
"""DocsTest: the project's documentation stays true to the repository (Python standard library).

    tests/docs_test.py SOURCE_DIR [ROVER_BENCH]

Fails (exit 1, one line per finding) when:
  (a) a file of the repository (tracked, or new and not ignored) names the original
      specification the repository does not ship: its directory (a parent's "shared" folder,
      its "design" subfolder) or one of its three file names (STALE below);
  (b) a relative link of README.md, docs/*.md or scenarios/*.md points to a missing file or to
      a heading anchor the target does not have (GitHub's heading slugs); a docs/<page>.md or
      docs/<page>.md#<anchor> pointer in the code (core/ sim/ scenarios/ bench/ tests/ fuzz/)
      does the same; or a section number (a section sign and N) in the code, README or docs
      has no heading "N." in docs/algorithms.md;
  (c) a JSON key of an output file is not documented: every key name at every depth must appear
      in docs/outputs.md inside backticks (as the whole code span, or as one of the identifiers
      in it, so `perf.stages_s` documents both `perf` and `stages_s`). Keys that are names of
      things rather than fields (a feature's name, a method's name in map.json, a file name) are
      not checked, their children are. The expanded scenario (`scenario_expanded`, map.json's
      `params`) is checked the same way against scenarios/FORMAT.md. Elements of a list are
      checked once, as one. The CSV columns of trajectory.csv and events.csv and the fields of
      scan.pcd are checked too. The files: the committed results/reference/**/run.json,
      events.csv and trajectory.csv, results/ci/summary.json, results/map_example/map.json and
      results/marscape_terrain/terrain.json; and, when ROVER_BENCH is given, fresh outputs of
      this binary from short commands (a 1 s run with localization error, a map of a small
      cloud with every method and features, a scan, a scene, a terrain);
  (d) the figures in docs/img/ differ from what docs/img/make_figures.py writes now.
Before all that, each check is run on a planted fault and must report it, so that none of them
can pass vacuously.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

# The stale names, assembled so that this file does not contain them itself.
STALE = [b"../" + b"shared", b"shared/" + b"design"] + [
    name.encode() + b".md" for name in ("ALGORITHMS", "INTERFACE", "ARCHITECTURE")]
CODE_DIRS = ("core", "sim", "scenarios", "bench", "tests", "fuzz")
CODE_EXT = (".h", ".cc", ".cpp", ".py", ".sh", ".yaml", ".yml", ".txt", ".cmake", ".in", ".xml")


# ---- (a) stale references ---------------------------------------------------------------------


def repo_files(root):
    """Tracked files and new, not ignored ones (a walk skipping build dirs without git)."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z", "--cached", "--others",
                              "--exclude-standard"], check=True, capture_output=True).stdout
        files = sorted({f for f in out.decode().split("\0") if f})
        return [f for f in files if os.path.isfile(os.path.join(root, f))]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if not (x.startswith("build") or x.startswith("."))]
            files += [os.path.relpath(os.path.join(d, x), root) for x in names]
        return sorted(files)


def stale_findings(name, data):
    found = []
    for pattern in STALE:
        at = data.find(pattern)
        if at >= 0:
            if b"\0" in data[:8192]:
                found.append(f"{name}: names {pattern.decode()} (binary file, byte {at})")
            else:
                line = data.count(b"\n", 0, at) + 1
                found.append(f"{name}:{line}: names {pattern.decode()}")
    return found


def check_stale(root):
    found = []
    for f in repo_files(root):
        with open(os.path.join(root, f), "rb") as fh:
            found += stale_findings(f, fh.read())
    return found


# ---- (b) links and anchors --------------------------------------------------------------------


def slug(heading):
    """GitHub's anchor of a heading: rendered text, lower case, punctuation dropped, spaces to -."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links and images: their text
    text = text.replace("`", "").replace("*", "")
    text = text.strip().lower()
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


def anchors(md_text):
    """The anchors of a markdown file's headings (duplicates get -1, -2, ... as on GitHub)."""
    seen, out = {}, set()
    in_code = False
    for line in md_text.splitlines():
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        m = None if in_code else re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
        if m:
            base = slug(m.group(2))
            k = seen.get(base, 0)
            out.add(base if k == 0 else f"{base}-{k}")
            seen[base] = k + 1
    return out


def md_links(md_text):
    """(line, target) of the inline links and images outside code blocks and code spans."""
    links, in_code = [], False
    for n, line in enumerate(md_text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            in_code = not in_code
            continue
        if in_code:
            continue
        line = re.sub(r"`[^`]*`", "", line)
        for m in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", line):
            links.append((n, m.group(1)))
    return links


class AnchorCache:
    def __init__(self):
        self.cache = {}

    def of(self, path):
        if path not in self.cache:
            with open(path, encoding="utf-8") as f:
                self.cache[path] = anchors(f.read())
        return self.cache[path]


def check_target(root, base_dir, where, target, cache):
    """A finding for the relative link `target` seen at `where` (relative to base_dir), or
    None. Absolute URLs are not checked; an anchor is checked when the target is a .md file."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
        return None
    path, _, anchor = target.partition("#")
    full = os.path.normpath(os.path.join(base_dir, path))
    if not os.path.exists(full):
        return f"{where}: link to {target}: no such file"
    if anchor and full.endswith(".md") and anchor not in cache.of(full):
        return f"{where}: link to {target}: {os.path.relpath(full, root)} has no heading #{anchor}"
    return None


def markdown_files(root):
    files = ["README.md"]
    for d in ("docs", "scenarios"):
        files += sorted(os.path.join(d, f) for f in os.listdir(os.path.join(root, d))
                        if f.endswith(".md"))
    return files


def algorithms_sections(root):
    with open(os.path.join(root, "docs", "algorithms.md"), encoding="utf-8") as f:
        return {int(m.group(1)) for m in re.finditer(r"^## (\d+)\. ", f.read(), re.M)}


def section_findings(name, text, sections):
    found = []
    for n, line in enumerate(text.splitlines(), 1):
        for m in re.finditer(r"§(\d+)(?:-(\d+))?", line):
            for g in (m.group(1), m.group(2)):
                if g is not None and int(g) not in sections:
                    found.append(f"{name}:{n}: §{g}: docs/algorithms.md has no section {g}")
    return found


def check_links(root):
    found, cache = [], AnchorCache()
    sections = algorithms_sections(root)
    for md in markdown_files(root):
        full = os.path.join(root, md)
        with open(full, encoding="utf-8") as f:
            text = f.read()
        own = anchors(text)
        for n, target in md_links(text):
            where = f"{md}:{n}"
            if target.startswith("#"):
                if target[1:] not in own:
                    found.append(f"{where}: link to {target}: no such heading in {md}")
                continue
            r = check_target(root, os.path.dirname(full), where, target, cache)
            if r:
                found.append(r)
        found += section_findings(md, text, sections)
    for d in CODE_DIRS:
        for dirpath, dirs, names in os.walk(os.path.join(root, d)):
            for name in names:
                if not (name.endswith(CODE_EXT) or name == "CMakeLists.txt"):
                    continue
                full = os.path.join(dirpath, name)
                rel = os.path.relpath(full, root)
                try:
                    with open(full, encoding="utf-8") as f:
                        text = f.read()
                except UnicodeDecodeError:
                    continue
                for n, line in enumerate(text.splitlines(), 1):
                    for m in re.finditer(r"\bdocs/([A-Za-z0-9_./-]+?\.(?:md|svg))(#[A-Za-z0-9_-]+)?",
                                         line):
                        target = "docs/" + m.group(1) + (m.group(2) or "")
                        r = check_target(root, root, f"{rel}:{n}", target, cache)
                        if r:
                            found.append(r)
                found += section_findings(rel, text, sections)
    return found


# ---- (c) output fields ------------------------------------------------------------------------


def documented_names(md_text):
    """Every code span of a markdown text, and every identifier inside one."""
    names = set()
    for span in re.findall(r"`([^`\n]+)`", md_text):
        names.add(span)
        names.update(re.findall(r"[A-Za-z0-9_]+", span))
    return names


def key_names(obj, path, rules, out, doc="outputs"):
    """Appends (doc, path, key) for every key to check. rules(path, key) says what a key of
    the output is: 'check' (a field: documented in docs/outputs.md), 'name' (it names a thing,
    a feature or a method: not checked, its value is) or 'format' (a field whose value is a
    scenario, whose keys are documented in scenarios/FORMAT.md). Lists: each element, once."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            kind = rules(path, k) if doc == "outputs" else "check"
            if kind == "name":
                key_names(v, path + ("<name>",), rules, out, doc)
                continue
            out.append((doc, path + (k,), k))
            key_names(v, path + (k,), rules, out, "format" if kind == "format" else doc)
    elif isinstance(obj, list):
        for v in obj:
            key_names(v, path + ("[]",), rules, out, doc)


def run_rules(path, key):
    if path and path[-1] == "features":
        return "name"
    if key == "scenario_expanded":
        return "format"
    return "check"


def map_rules(methods):
    def rules(path, key):
        if path and path[-1] in ("features", "files"):
            return "name"
        if key in methods:
            return "name"
        if path == () and key == "params":
            return "format"
        return run_rules(path, key)
    return rules


def file_rules(path, key):
    if path and path[-1] in ("features", "files"):
        return "name"
    return run_rules(path, key)


def undocumented_keys(obj, rules, outputs_names, format_names):
    """The (doc, dotted path) of every key of obj that its doc does not mention."""
    keys, out = [], []
    key_names(obj, (), rules, keys)
    for doc, path, key in keys:
        names = outputs_names if doc == "outputs" else format_names
        # A key with dots (statistics' "map_quality.auc") is documented as a whole or by parts.
        if key in names or all(part in names for part in key.split(".")):
            continue
        item = (doc, ".".join(path).replace(".[]", "[]"))
        if item not in out:
            out.append(item)
    return out


def field_findings(name, obj, rules, outputs_names, format_names):
    return [f"{name}: key {label} is not documented in "
            f"{'docs/outputs.md' if doc == 'outputs' else 'scenarios/FORMAT.md'}"
            for doc, label in undocumented_keys(obj, rules, outputs_names, format_names)]


def csv_findings(name, header, outputs_names):
    return [f"{name}: column {c} is not documented in docs/outputs.md"
            for c in header.strip().split(",") if c not in outputs_names]


def fresh_outputs(root, exe, tmp):
    """Short commands of this binary: {file kind: [paths]}."""
    def run(*args):
        p = subprocess.run([exe, *args, "--quiet"], capture_output=True, text=True)
        if p.returncode != 0:
            raise RuntimeError(f"rover-bench {' '.join(args)}: exit {p.returncode}: {p.stderr}")
    # One rock (features, a hazard for map_quality) on a small field, so that each command
    # takes a fraction of a second of CPU.
    scenario = [os.path.join(root, "scenarios", "ci", "ci_rock_in_path.yaml"),
                "--set", "terrain.size=[16,8]", "--set", "rover.start=[-6,0,0]",
                "--set", "mission.waypoints=[[6,0]]"]
    # Localization error: outcome's final_* fields; blind: a run without a map.
    run("run", *scenario, "--method", "roughness,blind", "--jobs", "2",
        "--set", "mission.timeout=0.3", "--set", "localization.position_noise=0.01",
        "--out", os.path.join(tmp, "run"))
    cloud = os.path.join(tmp, "cloud.xyz")
    with open(cloud, "w") as f:
        for a in range(60):
            for b in range(40):
                x, y = 0.05 * a + 0.01, 0.05 * b + 0.01
                z = 0.3 if 1.0 < x < 1.5 and 0.8 < y < 1.2 else 0.002 * ((a * 7 + b * 13) % 5)
                f.write(f"{x:.3f} {y:.3f} {z:.4f} {0.001 * (a + b):.3f}\n")
    features = os.path.join(tmp, "features.json")
    with open(features, "w") as f:
        json.dump({"features": [{"name": "block", "box": [1.0, 0.8, 1.5, 1.2]}]}, f)
    run("map", "--points", cloud, "--method", "roughness,pta,roughness_hazard,gestalt",
        "--features", features, "--layers", "roughness", "--out", os.path.join(tmp, "map"))
    run("scan", *scenario, "--out", os.path.join(tmp, "scan"))
    run("scene", *scenario, "--out", os.path.join(tmp, "scene"))
    run("terrain", *scenario, "--out", os.path.join(tmp, "terrain"))
    j = lambda *p: os.path.join(tmp, *p)
    return {
        "run": [j("run", "roughness", "run.json"), j("run", "blind", "run.json")],
        "summary": [j("run", "summary.json")],
        "map": [j("map", "map.json")],
        "file": [j("scan", "scan.json"), j("scene", "scene.json"), j("terrain", "terrain.json")],
        "csv": [j("run", "roughness", "trajectory.csv"), j("run", "roughness", "events.csv")],
        "pcd": [j("scan", "scan.pcd")],
    }


def committed_outputs(root):
    ref = os.path.join(root, "results", "reference")
    runs, csvs = [], []
    for d, _, names in os.walk(ref):
        for n in names:
            if n == "run.json":
                runs.append(os.path.join(d, n))
            elif n in ("events.csv", "trajectory.csv"):
                csvs.append(os.path.join(d, n))
    j = lambda *p: os.path.join(root, "results", *p)
    return {"run": sorted(runs), "summary": [j("ci", "summary.json")],
            "map": [j("map_example", "map.json")],
            "file": [j("marscape_terrain", "terrain.json")], "csv": sorted(csvs), "pcd": []}


def check_fields(root, outputs, label="", base=None):
    """Findings for the output files of `outputs` ({kind: [paths]}); one line per undocumented
    key or column with the first file that has it and how many others do."""
    with open(os.path.join(root, "docs", "outputs.md"), encoding="utf-8") as f:
        out_names = documented_names(f.read())
    with open(os.path.join(root, "scenarios", "FORMAT.md"), encoding="utf-8") as f:
        fmt_names = documented_names(f.read())
    missing = {}  # message -> files
    for kind, paths in outputs.items():
        for p in paths:
            name = label + os.path.relpath(p, base or root)
            if kind == "csv":
                with open(p, encoding="utf-8") as f:
                    columns = f.readline().strip().split(",")
                items = [f"column {c} is not documented in docs/outputs.md"
                         for c in columns if c not in out_names]
            elif kind == "pcd":
                with open(p, "rb") as f:
                    head = f.read(400).decode("ascii", "replace")
                fields = re.search(r"^FIELDS (.*)$", head, re.M).group(1).split()
                items = [f"field {x} is not documented in docs/outputs.md"
                         for x in fields if x not in out_names]
            else:
                with open(p, encoding="utf-8") as f:
                    obj = json.load(f)
                if kind == "map":
                    rules = map_rules(set(obj.get("methods", [])))
                elif kind == "file":
                    rules = file_rules
                else:
                    rules = run_rules
                items = [f"key {k} is not documented in "
                         f"{'docs/outputs.md' if d == 'outputs' else 'scenarios/FORMAT.md'}"
                         for d, k in undocumented_keys(obj, rules, out_names, fmt_names)]
            for item in items:
                missing.setdefault(item, []).append(name)
    found = []
    for item, files in missing.items():
        more = f" (and {len(files) - 1} other files)" if len(files) > 1 else ""
        found.append(f"{files[0]}: {item}{more}")
    return found


# ---- (d) figures ------------------------------------------------------------------------------


def check_figures(root, tmp):
    out = os.path.join(tmp, "img")
    p = subprocess.run([sys.executable, os.path.join(root, "docs", "img", "make_figures.py"),
                        "--out", out], capture_output=True, text=True)
    if p.returncode != 0:
        return [f"docs/img/make_figures.py failed: {p.stdout}{p.stderr}"]
    found = []
    committed = {f for f in os.listdir(os.path.join(root, "docs", "img")) if f.endswith(".svg")}
    for f in sorted(set(os.listdir(out)) | committed):
        a, b = os.path.join(out, f), os.path.join(root, "docs", "img", f)
        if not os.path.exists(b):
            found.append(f"docs/img/{f}: written by make_figures.py but not committed")
        elif not os.path.exists(a):
            found.append(f"docs/img/{f}: not written by make_figures.py (stale figure?)")
        else:
            with open(a, "rb") as x, open(b, "rb") as y:
                if x.read() != y.read():
                    found.append(f"docs/img/{f}: differs from make_figures.py's output "
                                 "(run python3 docs/img/make_figures.py)")
    return found


# ---- planted faults: each check must see one ----------------------------------------------------


def self_test(root):
    """Runs each check's core on a planted fault; returns the checks that missed theirs."""
    missed = []
    if not stale_findings("x.md", b"see " + STALE[0] + b"/design/x"):
        missed.append("(a) stale reference")
    if not stale_findings("x.h", b"// " + STALE[2]):
        missed.append("(a) stale file name")
    with tempfile.TemporaryDirectory() as d:
        md = os.path.join(d, "a.md")
        with open(md, "w") as f:
            f.write("# Title\n\n## Step height (Eq. 12)\n\n[ok](#step-height-eq-12) "
                    "[bad](b.md) [bad anchor](a.md#nope)\n")
        cache = AnchorCache()
        links = md_links(open(md).read())
        results = [check_target(d, d, "a.md", t, cache) for _, t in links if not t.startswith("#")]
        if "step-height-eq-12" not in anchors(open(md).read()) or sum(1 for r in results if r) != 2:
            missed.append("(b) links and anchors")
    if not section_findings("x.h", "// see \u00a799", {1, 2}):
        missed.append("(b) section numbers")
    names = documented_names("| `outcome` | `time_s` | `features` |")
    obj = {"outcome": {"time_s": 1, "undocumented_field": 2}, "features": {"rock": {"time_s": 0}}}
    found = field_findings("run.json", obj, run_rules, names, set())
    if len(found) != 1 or "undocumented_field" not in found[0]:
        missed.append("(c) output fields")
    if not csv_findings("x.csv", "t,unknown_column", names):
        missed.append("(c) csv columns")
    return missed


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    root = os.path.abspath(sys.argv[1])
    exe = sys.argv[2] if len(sys.argv) == 3 else None
    missed = self_test(root)
    if missed:
        print("DocsTest: a check did not see its planted fault: " + ", ".join(missed))
        return 1
    tmp = tempfile.mkdtemp(prefix="rover_docs_test_")
    try:
        found = check_stale(root)
        found += check_links(root)
        found += check_fields(root, committed_outputs(root))
        if exe:
            fresh = fresh_outputs(root, exe, os.path.join(tmp, "out"))
            found += check_fields(root, fresh, label="fresh output ", base=os.path.join(tmp, "out"))
        found += check_figures(root, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    for f in found:
        print(f)
    print(f"DocsTest: {len(found)} finding(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
