#!/usr/bin/env python3
"""The README's bad-input table, produced by running rover-bench on each bad input.

Every case below makes its input files in a fresh directory, runs one rover-bench command there
(relative paths, so the messages name the file as a user would see it) and records the exit code
and the message on stderr. A case also states what it must do: exit 2 (or the exit it names),
one message line, and nothing left in its --out directory (no staging, no half-written file). A
case that does otherwise is an error of this script, whatever the table says.

    bench/tools/bad_input_table.py BUILD/bin/rover-bench            print the table
    bench/tools/bad_input_table.py BUILD/bin/rover-bench --write README.md
    bench/tools/bad_input_table.py BUILD/bin/rover-bench --check README.md

--write replaces the table between the README's markers; --check (the test BadInputTable)
exits 1 if a case misbehaves or the README's table is not what the binary says now.
"""
import argparse
import json
import os
import pathlib
import struct
import subprocess
import sys
import tempfile

BEGIN = "<!-- bad-input-table: begin (bench/tools/bad_input_table.py --write README.md) -->"
END = "<!-- bad-input-table: end -->"

FLAT = """version: 1
name: flat
seed: 7
terrain: {size: [20, 10], resolution: 0.1, base: {type: flat}}
rover: {start: [-8, 0, 0]}
mission: {waypoints: [[8, 0]], goal_radius: 1.0, timeout: 20}
"""


def pcd_header(fields, size, type_, count, points, data):
    return ("VERSION .7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\nWIDTH %d\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA %s\n" %
            (fields, size, type_, count, points, points, data)).encode()


def flt_max_cloud():
    """400 points of a plane, one in ten an FLT_MAX 'no return' marker."""
    out = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 400, "binary")
    for i in range(400):
        if i % 10 == 0:
            out += struct.pack("<3f", 3.4028235e38, 3.4028235e38, 3.4028235e38)
        else:
            out += struct.pack("<3f", (i % 20) * 0.05, (i // 20) * 0.05, 0.0)
    return out


def png_chunk(kind, body):
    import zlib
    return struct.pack(">I", len(body)) + kind + body + struct.pack(
        ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def huge_png():
    """A valid PNG header declaring 30,000 x 30,000 16-bit pixels and a few bytes of data."""
    import zlib
    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 16, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) +
            png_chunk(b"IDAT", zlib.compress(b"\0" * 64)) + png_chunk(b"IEND", b""))


def nan_tiff():
    """A 4 x 4 float32 TIFF whose every pixel is NaN (baseline TIFF, one strip)."""
    w = h = 4
    pixels = struct.pack("<16f", *([float("nan")] * 16))
    entries = [(256, 3, 1, w), (257, 3, 1, h), (258, 3, 1, 32), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, 0), (277, 3, 1, 1), (278, 3, 1, h), (279, 4, 1, len(pixels)),
               (339, 3, 1, 3)]
    ifd_offset = 8
    data_offset = ifd_offset + 2 + 12 * len(entries) + 4
    ifd = struct.pack("<H", len(entries))
    for tag, typ, count, value in entries:
        if tag == 273:
            value = data_offset
        if typ == 3:
            ifd += struct.pack("<HHIHH", tag, typ, count, value, 0)
        else:
            ifd += struct.pack("<HHII", tag, typ, count, value)
    ifd += struct.pack("<I", 0)
    return b"II*\0" + struct.pack("<I", ifd_offset) + ifd + pixels


def deep_json(depth):
    return ("[" * depth + "]" * depth).encode()


# Each case: (input as the table shows it, {file: bytes}, command arguments, expected exit).
# The command always writes to "out" (checked empty afterwards) where it takes --out.
CASES = [
    ("Scenario file that does not exist", {}, ["run", "missing.yaml", "--out", "out"], 2),
    ("Scenario: unknown key", {"s.yaml": FLAT.replace("goal_radius", "goal_raduis").encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: value out of range", {"s.yaml": FLAT.replace("resolution: 0.1",
                                                             "resolution: -0.1").encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: wrong type", {"s.yaml": FLAT.replace("timeout: 20", "timeout: soon").encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: YAML syntax error", {"s.yaml": FLAT.replace("[8, 0]]", "[8, 0]").encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: an anchor that refers to itself",
     {"s.yaml": FLAT.replace("mission: {", "mission: &m {extra: *m, ").encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: a 'billion laughs' of aliases",
     {"s.yaml": (FLAT + "".join(
         "l%d: &l%d [%s]\n" % (i, i, ", ".join(["*l%d" % (i - 1)] * 10)) if i else
         "l0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" for i in range(9))).encode()},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: text that is not UTF-8",
     {"s.yaml": FLAT.replace("name: flat", "name: fl\xe4t").encode("latin-1")},
     ["run", "s.yaml", "--out", "out"], 2),
    ("Scenario: a rock field of millions of rocks",
     {"s.yaml": FLAT.replace("size: [20, 10], resolution: 0.1, base: {type: flat}}",
                             "size: [2000, 2000], resolution: 1, base: {type: flat}, features: "
                             "[{type: rock_field, center: [0, 0], radius: 990, k: 0.5, "
                             "min_diameter: 0.001, max_diameter: 0.01}]}").encode()},
     ["terrain", "s.yaml", "--out", "out"], 2),
    ("Scenario: an 8,000 m terrain at 1 mm",
     {"s.yaml": FLAT.replace("size: [20, 10], resolution: 0.1",
                             "size: [8000, 8000], resolution: 0.001").encode()},
     ["terrain", "s.yaml", "--out", "out"], 2),
    ("`--set` of a key that does not exist", {"s.yaml": FLAT.encode()},
     ["run", "s.yaml", "--set", "rover.wheels=6", "--out", "out"], 2),
    ("`--set` with an alias to itself", {"s.yaml": FLAT.encode()},
     ["run", "s.yaml", "--set", "mission=&m {goal_radius: *m}", "--out", "out"], 2),
    ("`--seed -1`", {"s.yaml": FLAT.encode()}, ["run", "s.yaml", "--seed", "-1", "--out", "out"],
     2),
    ("Unknown method", {"s.yaml": FLAT.encode()},
     ["run", "s.yaml", "--method", "roughnes", "--out", "out"], 2),
    ("Suite: the `runs` key twice",
     {"s.yaml": FLAT.encode(),
      "suite.yaml": b"name: x\nruns:\n  - {scenario: s.yaml, seeds: [1]}\n"
                    b"runs:\n  - {scenario: s.yaml, seeds: [2]}\n"},
     ["suite", "suite.yaml", "--out", "out"], 2),
    ("Summary: JSON nested 100,000 deep", {"a.json": deep_json(100000)},
     ["check", "a.json", "a.json"], 2),
    ("Summary: a number out of range (`1e999`)", {"a.json": b'{"runs": [{"time_s": 1e999}]}'},
     ["check", "a.json", "a.json"], 2),
    ("PCD: `COUNT` that overflows the point size",
     {"c.pcd": pcd_header("x y z", "4 4 4", "F F F", "4611686018427387901 1 1", 10, "binary") +
      b"\0" * 120},
     ["map", "--points", "c.pcd", "--out", "out"], 2),
    ("PCD: fewer bytes than `POINTS` declares",
     {"c.pcd": pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1000, "binary") + b"\0" * 120},
     ["map", "--points", "c.pcd", "--out", "out"], 2),
    ("PCD: 10^12 points declared",
     {"c.pcd": pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 10 ** 12, "binary")},
     ["map", "--points", "c.pcd", "--out", "out"], 2),
    ("PLY: a face list of 2^32 - 1 entries",
     {"c.ply": b"ply\nformat binary_little_endian 1.0\nelement face 1\n"
               b"property list uint int vertex_indices\nelement vertex 1\nproperty float x\n"
               b"property float y\nproperty float z\nend_header\n" +
               struct.pack("<I3f", 2 ** 32 - 1, 0, 0, 0)},
     ["map", "--points", "c.ply", "--out", "out"], 2),
    ("Text cloud: a line that is not `x y z [t]`", {"c.xyz": b"0 0 0\n1 0 0\n0 1 zero\n"},
     ["map", "--points", "c.xyz", "--out", "out"], 2),
    ("Cloud: every point NaN", {"c.xyz": b"nan nan nan\n" * 20},
     ["map", "--points", "c.xyz", "--out", "out"], 2),
    ("Cloud: one point in ten an FLT_MAX marker (dropped and counted)",
     {"c.pcd": flt_max_cloud()}, ["map", "--points", "c.pcd", "--quiet", "--out", "out"], 0),
    ("DEM: a PNG declaring 30,000 x 30,000 pixels", {"d.png": huge_png()},
     ["map", "--dem", "d.png", "--resolution", "0.05", "--out", "out"], 2),
    ("DEM: a TIFF whose every pixel is NaN", {"d.tif": nan_tiff()},
     ["map", "--dem", "d.tif", "--resolution", "0.05", "--out", "out"], 2),
    ("DEM: a cell smaller than 2 pixels", {"d.tif": nan_tiff()},
     ["map", "--dem", "d.tif", "--resolution", "0.5", "--cell", "0.2", "--out", "out"], 2),
    ("Output directory is a file", {"s.yaml": FLAT.encode(), "out": b"not a directory\n"},
     ["terrain", "s.yaml", "--out", "out"], 2),
]


def leftovers(workdir, made):
    """Files the command left in workdir beyond its inputs (and beyond out/ for exit 0)."""
    found = []
    for path in sorted(pathlib.Path(workdir).rglob("*")):
        rel = path.relative_to(workdir).as_posix()
        if rel in made:
            continue
        found.append(rel)
    return found


def run_case(binary, case):
    title, files, args, expected = case
    with tempfile.TemporaryDirectory(prefix="rover-bad-input-") as work:
        for name, data in files.items():
            (pathlib.Path(work) / name).write_bytes(data)
        proc = subprocess.run([binary] + args, cwd=work, capture_output=True, timeout=120)
        problems = []
        if proc.returncode != expected:
            problems.append("exit %d, expected %d" % (proc.returncode, expected))
        lines = [l for l in proc.stderr.decode("utf-8", "replace").splitlines() if l.strip()]
        left = leftovers(work, set(files))
        if expected == 0:
            report = json.loads((pathlib.Path(work) / "out" / "map.json").read_text())
            message = "map.json: input.dropped_out_of_range = %d of %d points" % (
                report["input"]["dropped_out_of_range"], report["input"]["points_read"])
            left = [l for l in left if not l.startswith("out")]
        else:
            # CLI11's hint after a command-line error is the one second line allowed.
            if lines[1:] == ["Run with --help for the usage."]:
                lines = lines[:1]
            if len(lines) != 1:
                problems.append("%d lines on stderr, expected 1: %r" % (len(lines), lines))
            message = lines[0] if lines else ""
            if proc.stdout.strip():
                problems.append("printed on stdout: %r" % proc.stdout[:200])
        if left:
            problems.append("left behind: %s" % ", ".join(left))
        command = "rover-bench " + " ".join(
            a if a and " " not in a and "{" not in a else "'%s'" % a for a in args)
        return title, command, proc.returncode, message, problems


def cell(text):
    return text.replace("|", "\\|").replace("\n", " ")


def table(rows):
    out = ["| input | command | exit | message |", "|---|---|---|---|"]
    for title, command, code, message, _ in rows:
        out.append("| %s | `%s` | %d | %s |" % (cell(title), cell(command), code,
                                               "`%s`" % cell(message) if message else ""))
    return "\n".join(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("binary", help="the rover-bench binary")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--write", metavar="README", help="replace the table in this file")
    group.add_argument("--check", metavar="README", help="exit 1 if the table differs")
    opts = parser.parse_args()
    binary = os.path.abspath(opts.binary)
    rows = [run_case(binary, case) for case in CASES]
    bad = [(r[0], p) for r in rows for p in r[4]]
    for title, problem in bad:
        print("bad_input_table: %s: %s" % (title, problem), file=sys.stderr)
    text = table(rows)
    if not (opts.write or opts.check):
        print(text)
        return 1 if bad else 0
    readme = pathlib.Path(opts.write or opts.check)
    content = readme.read_text()
    if BEGIN not in content or END not in content:
        print("bad_input_table: %s: no table markers %r ... %r" % (readme, BEGIN, END),
              file=sys.stderr)
        return 1
    head, rest = content.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = head + BEGIN + "\n" + text + "\n" + END + tail
    if opts.write:
        readme.write_text(new)
        return 1 if bad else 0
    if new != content:
        print("bad_input_table: the table in %s is not what %s says now; regenerate it with "
              "bench/tools/bad_input_table.py %s --write %s" %
              (readme, opts.binary, opts.binary, readme), file=sys.stderr)
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
