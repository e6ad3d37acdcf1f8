#!/usr/bin/env python3
"""Writes the seed corpora of fuzz/ (fuzz/corpus/TARGET/*): small valid files of each format
the readers take and a few edge cases. Standard library only; run from anywhere, it rewrites
the generated seeds in place (the scenario, suite and summary seeds are written here too)."""
import json
import os
import struct
import zlib

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
ROOT = os.path.dirname(os.path.dirname(HERE))


def put(target, name, data):
    d = os.path.join(HERE, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


POINTS = [(0.1 * i, 0.05 * i, 0.01 * i * i, 0.001 * i) for i in range(8)]
FLT_MAX = 3.4028234663852886e38

# ---- PCD ---------------------------------------------------------------------------------


def pcd_header(fields, sizes, types, counts, n, data):
    return ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
            f"FIELDS {' '.join(fields)}\nSIZE {' '.join(map(str, sizes))}\n"
            f"TYPE {' '.join(types)}\nCOUNT {' '.join(map(str, counts))}\n"
            f"WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n")


def lzf_literals(raw):
    out = bytearray()
    for k in range(0, len(raw), 32):
        chunk = raw[k:k + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


put("fuzz_pcd", "ascii.pcd",
    pcd_header("x y z t".split(), [4, 4, 4, 8], "F F F F".split(), [1] * 4, len(POINTS), "ascii") +
    "".join(f"{x} {y} {z} {t}\n" for x, y, z, t in POINTS))
put("fuzz_pcd", "ascii_count_nan.pcd",
    pcd_header(["x", "y", "z", "rgb"], [4, 4, 4, 1], "F F F U".split(), [1, 1, 1, 3], 3, "ascii") +
    "1 2 3 4 5 6\nnan 0 0 1 1 1\n3.4e38 -3.4e38 1e30 0 0 0\n")
rows = b"".join(struct.pack("<fffHd", x, y, z, i, t) for i, (x, y, z, t) in enumerate(POINTS))
put("fuzz_pcd", "binary.pcd",
    pcd_header(["x", "y", "z", "ring", "t"], [4, 4, 4, 2, 8], "F F F U F".split(), [1] * 5,
               len(POINTS), "binary").encode() + rows)
put("fuzz_pcd", "binary_flt_max.pcd",
    pcd_header(["x", "y", "z"], [4, 4, 4], "F F F".split(), [1] * 3, 2, "binary").encode() +
    struct.pack("<fff", FLT_MAX, 1, 2) + struct.pack("<fff", 1, 2, 3))
cols = b"".join(b"".join(struct.pack("<f", p[a]) for p in POINTS) for a in range(3))
put("fuzz_pcd", "binary_compressed.pcd",
    pcd_header(["x", "y", "z"], [4, 4, 4], "F F F".split(), [1] * 3, len(POINTS),
               "binary_compressed").encode() +
    struct.pack("<II", len(lzf_literals(cols)), len(cols)) + lzf_literals(cols))
put("fuzz_pcd", "ints_padding.pcd",
    pcd_header(["_", "x", "y", "z"], [1, 2, 4, 8], "U I U I".split(), [3, 1, 1, 1], 1,
               "binary").encode() + b"\0\0\0" + struct.pack("<hIq", -5, 7, -9))

# ---- PLY ---------------------------------------------------------------------------------

ply_head = ("ply\nformat {} 1.0\ncomment seed\nelement vertex {}\nproperty float x\n"
            "property float y\nproperty float z\nproperty double time\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
put("fuzz_ply", "ascii.ply", ply_head.format("ascii", len(POINTS)) +
    "".join(f"{x} {y} {z} {t}\n" for x, y, z, t in POINTS) + "3 0 1 2\n")
for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
    body = b"".join(struct.pack(e + "fffd", *p) for p in POINTS)
    put("fuzz_ply", fmt + ".ply", ply_head.format(fmt, len(POINTS)).encode() + body +
        struct.pack(e + "Biii", 3, 0, 1, 2))
put("fuzz_ply", "list_in_vertex.ply",
    ("ply\nformat binary_little_endian 1.0\nelement edge 1\nproperty int a\n"
     "element vertex 2\nproperty list uint8 int16 n\nproperty double x\nproperty double y\n"
     "property double z\nend_header\n").encode() + struct.pack("<i", 4) +
    struct.pack("<Bhddd", 1, 9, 1.0, 2.0, 3.0) + struct.pack("<Bddd", 0, 1e30, 2.0, FLT_MAX))

# ---- xyz ---------------------------------------------------------------------------------

put("fuzz_xyz", "plain.xyz", "".join(f"{x} {y} {z}\n" for x, y, z, _ in POINTS))
put("fuzz_xyz", "time_commas.xyz",
    "# x, y, z, t\n" + "".join(f"{x}, {y},{z} ,{t}\r\n" for x, y, z, t in POINTS))
put("fuzz_xyz", "edge.xyz", "\n  # comment\n1 2 3\nnan 1 2\ninf -inf 0\n3.4e38 1e30 -1e999\n"
    "+1.5e-3 -0 2e7 99\n")

# ---- DEM: 16-bit PNG, TIFF ----------------------------------------------------------------


def png(width, height, depth, colour, raw_rows):
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff))
    ihdr = struct.pack(">IIBBBBB", width, height, depth, colour, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) +
            chunk(b"IDAT", zlib.compress(raw_rows)) + chunk(b"IEND", b""))


w, h = 6, 4
rows16 = b"".join(b"\0" + b"".join(struct.pack(">H", 1000 + 37 * r + 11 * c) for c in range(w))
                  for r in range(h))
put("fuzz_dem_png", "dem16.png", png(w, h, 16, 0, rows16))
put("fuzz_dem_png", "one_pixel.png", png(1, 1, 16, 0, b"\0\xff\xff"))
put("fuzz_dem_png", "grey8.png", png(2, 2, 8, 0, b"\0\1\2\0\3\4"))
put("fuzz_dem_png", "truncated.png", png(w, h, 16, 0, rows16)[:60])


def tiff(width, height, bits, fmt, pixels, extra=(), tiled=False):
    """A little-endian baseline TIFF, one strip (or one tile), tags sorted."""
    data_offset = 8
    entries = []  # (tag, type, count, value bytes)

    def tag(t, typ, values):
        fmt_char = {3: "H", 4: "I", 12: "d", 2: None}[typ]
        raw = values if typ == 2 else struct.pack("<" + fmt_char * len(values), *values)
        count = len(values) if typ != 2 else len(raw)
        entries.append((t, typ, count, raw))
    tag(256, 3, [width])
    tag(257, 3, [height])
    tag(258, 3, [bits])
    tag(259, 3, [1])
    tag(262, 3, [1])
    tag(277, 3, [1])
    tag(339, 3, [fmt])
    if tiled:
        tag(322, 3, [16])
        tag(323, 3, [16])
    else:
        tag(278, 3, [height])
    for e in extra:
        tag(*e)
    # Pixel data right after the header, then the IFD, then out-of-line values.
    ifd_offset = data_offset + len(pixels)
    ifd_offset += ifd_offset % 2
    n = len(entries) + 2
    out_of_line = ifd_offset + 2 + 12 * n + 4
    tag_data = bytearray()
    ifd = []
    entries.append((324 if tiled else 273, 4, 1, struct.pack("<I", data_offset)))
    entries.append((325 if tiled else 279, 4, 1, struct.pack("<I", len(pixels))))
    entries.sort()
    for t, typ, count, raw in entries:
        if len(raw) <= 4:
            ifd.append(struct.pack("<HHI", t, typ, count) + raw.ljust(4, b"\0"))
        else:
            ifd.append(struct.pack("<HHII", t, typ, count, out_of_line + len(tag_data)))
            tag_data += raw + (b"\0" if len(raw) % 2 else b"")
    body = b"II*\0" + struct.pack("<I", ifd_offset) + pixels
    body += b"\0" * (ifd_offset - len(body))
    return body + struct.pack("<H", n) + b"".join(ifd) + b"\0\0\0\0" + bytes(tag_data)


geo = [(33550, 12, [0.5, 0.5, 0.0]), (33922, 12, [0, 0, 0, 10.0, 22.0, 0]),
       (34735, 3, [1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1]), (42113, 2, b"-9999\0")]
floats = b"".join(struct.pack("<f", 0.25 * r - 0.125 * c) for r in range(h) for c in range(w))
put("fuzz_dem_tiff", "float32_geo.tif", tiff(w, h, 32, 3, floats, geo))
put("fuzz_dem_tiff", "int16.tif",
    tiff(w, h, 16, 1, b"".join(struct.pack("<H", 500 + k) for k in range(w * h))))
put("fuzz_dem_tiff", "all_nan.tif",
    tiff(2, 2, 32, 3, struct.pack("<ffff", *[float("nan")] * 4), geo))
put("fuzz_dem_tiff", "float64_tiled.tif",
    tiff(3, 2, 64, 3, b"".join(struct.pack("<d", 1e30 if k == 4 else k) for k in range(256)),
         tiled=True))

# ---- scenario, suite, summary --------------------------------------------------------------

for name in ("flat.yaml", "rockyard.yaml", "ci/ci_ledge.yaml", "ci/ci_bumps.yaml"):
    with open(os.path.join(ROOT, "scenarios", name), "rb") as f:
        put("fuzz_scenario", os.path.basename(name), f.read())
put("fuzz_scenario", "minimal_set.yaml",
    "version: 1\nmission: {waypoints: [[10, 0]]}\nrover: {start: [0, 0, 0]}\n"
    "\0terrain.features=[{type: rock, center: [3, 0], size: [0.5, 0.4, 0.3]}]")
put("fuzz_scenario", "anchors.yaml",
    "version: 1\nrover: &r {start: [0, 0, 0]}\nmission: {waypoints: &w [[10, 0], [5, 5]]}\n"
    "terrain: {size: [20, 20], resolution: 0.1, features: [{type: rock_field, center: [0, 0], "
    "radius: 3, k: 0.05}]}\n\0map.K=2")
put("fuzz_scenario", "alias_cycle.yaml", "version: 1\nmission: &m {goal_radius: *m}\n")

for name in ("ci.yaml", "reference.yaml"):
    with open(os.path.join(ROOT, "scenarios", "suites", name), "rb") as f:
        put("fuzz_suite", name, f.read())
put("fuzz_suite", "sets_seeds.yaml",
    "version: 1\nname: s\nruns:\n  - scenario: ../flat.yaml\n    methods: [roughness, pta]\n"
    "    seeds: [1, 2, 18446744073709551615]\n    set: {terrain.size: [20, 20], map.K: 2}\n"
    "  - {scenario: ../ci/ci_ledge.yaml, methods: all}\n")
put("fuzz_suite", "aliases.yaml",
    "version: 1\nruns:\n  - &e {scenario: a.yaml, seeds: &s [1, 2]}\n  - {scenario: b.yaml, "
    "seeds: *s, set: {x: &v [1, [2, 3]], y: *v}}\n")


def run(scenario, method, seed, status, time_s, auc):
    return {"scenario": scenario, "method": method, "seed": seed, "dir": f"{scenario}-seed{seed}",
            "outcome": {"status": status, "reached_goal": status == "goal", "time_s": time_s,
                        "collisions": 0, "wheel_strikes": 1},
            "map_quality": None if auc is None else {"auc": auc}, "features": {"rock": {"x": 1}}}


summary = {"version": "seed", "runs": [run("flat", "roughness", 1, "goal", 12.5, 0.93),
                                       run("flat", "pta", 1, "timeout", 60.0, None),
                                       run("ledge", "blind", 2, "stuck", 3e1, 0.5)],
           "statistics": {"methods": {}}}
put("fuzz_summary", "summary.json", json.dumps(summary, indent=1))
put("fuzz_summary", "minimal.json", '{"runs": []}')
put("fuzz_summary", "edge.json",
    '{"runs": [{"scenario": "a", "method": "b", "seed": 18446744073709551615, "outcome": '
    '{"status": "diverged", "reached_goal": false, "time_s": -0.0, "collisions": 0, '
    '"wheel_strikes": 0}, "map_quality": {"auc": null}}], "statistics": {}, "x": [[[1e308]]]}')
