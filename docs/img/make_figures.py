#!/usr/bin/env python3
"""Writes the SVG figures of docs/ (Python standard library only).

    python3 docs/img/make_figures.py            # writes docs/img/*.svg
    python3 docs/img/make_figures.py --out DIR  # writes them into DIR instead

The numbers drawn come from the code, read from the source files at run time, so that a
figure cannot silently disagree with the code it explains:
  - the HDL-32E ring elevations: the expression of Hdl32eElevation in sim/lidar.cc;
  - the firings per revolution and the rate: LidarParams' defaults in sim/include/rover/sim/lidar.h;
  - the chunk side: kChunkShift in core/include/rover/core/grid_index.h;
  - the physics step: <option timestep> in models/rover.xml;
  - the LiDAR batch: LoopOptions::lidar_batch_period in bench/include/rover/bench/run/closed_loop.h.
The script fails (exit 1) if it cannot find one of them. DocsTest runs it into a temporary
directory and requires the committed SVGs to be identical to its output.
"""

import argparse
import math
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
MAST_HEIGHT_M = 2.0  # models/rover.xml: the `lidar` site stands 2.0 m above flat ground


def read(relative):
    with open(os.path.join(ROOT, relative), encoding="utf-8") as f:
        return f.read()


def find(pattern, relative, what):
    m = re.search(pattern, read(relative))
    if m is None:
        sys.exit(f"make_figures.py: cannot find {what} in {relative} (pattern {pattern!r})")
    return m


def code_numbers():
    """The constants the figures draw, from the source."""
    m = find(r"return \(([-\d.]+) \+ ring \* \(([\d.]+) / ([\d.]+)\)\) \* kPi / 180\.0;",
             "sim/lidar.cc", "Hdl32eElevation's expression")
    low, span, steps = float(m.group(1)), float(m.group(2)), float(m.group(3))
    lasers = int(find(r"kHdl32eLasers = (\d+);", "sim/include/rover/sim/lidar.h",
                      "kHdl32eLasers").group(1))
    firings = int(find(r"int firings_per_revolution = (\d+);", "sim/include/rover/sim/lidar.h",
                       "firings_per_revolution").group(1))
    rate = float(find(r"double rate_hz = ([\d.]+);", "sim/include/rover/sim/lidar.h",
                      "rate_hz").group(1))
    shift = int(find(r"kChunkShift = (\d+);", "core/include/rover/core/grid_index.h",
                     "kChunkShift").group(1))
    dt = float(find(r'<option timestep="([\d.]+)"', "models/rover.xml", "timestep").group(1))
    batch = float(find(r"double lidar_batch_period = ([\d.]+);",
                       "bench/include/rover/bench/run/closed_loop.h",
                       "lidar_batch_period").group(1))
    # (degrees x pi) / 180, in the order lidar.cc forms it.
    elevations = [(low + r * (span / steps)) * math.pi / 180.0 for r in range(lasers)]
    return {"elevations": elevations, "firings": firings, "rate": rate,
            "chunk": 1 << shift, "dt": dt, "batch": batch}


class Svg:
    """A small SVG writer: elements appended as text, numbers rounded for stable output."""

    def __init__(self, width, height, title):
        self.w, self.h = width, height
        self.items = [f"<title>{esc(title)}</title>"]

    def add(self, text):
        self.items.append(text)

    def line(self, x1, y1, x2, y2, stroke="#333", width=1.0, dash=None, marker=False):
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        extra += ' marker-end="url(#arrow)"' if marker else ""
        self.add(f'<line x1="{n(x1)}" y1="{n(y1)}" x2="{n(x2)}" y2="{n(y2)}" stroke="{stroke}" '
                 f'stroke-width="{n(width)}"{extra}/>')

    def rect(self, x, y, w, h, fill="none", stroke="#333", width=1.0, rx=0, dash=None):
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        self.add(f'<rect x="{n(x)}" y="{n(y)}" width="{n(w)}" height="{n(h)}" rx="{n(rx)}" '
                 f'fill="{fill}" stroke="{stroke}" stroke-width="{n(width)}"{extra}/>')

    def circle(self, x, y, r, fill="#333", stroke="none"):
        self.add(f'<circle cx="{n(x)}" cy="{n(y)}" r="{n(r)}" fill="{fill}" stroke="{stroke}"/>')

    def path(self, d, stroke="#333", width=1.0, fill="none", marker=False, dash=None):
        extra = ' marker-end="url(#arrow)"' if marker else ""
        extra += f' stroke-dasharray="{dash}"' if dash else ""
        self.add(f'<path d="{d}" stroke="{stroke}" stroke-width="{n(width)}" fill="{fill}"{extra}/>')

    def text(self, x, y, s, size=12, anchor="start", color="#111", weight="normal",
             italic=False):
        style = ' font-style="italic"' if italic else ""
        self.add(f'<text x="{n(x)}" y="{n(y)}" font-size="{n(size)}" text-anchor="{anchor}" '
                 f'fill="{color}" font-weight="{weight}"{style}>{esc(s)}</text>')

    def box(self, x, y, w, h, lines, fill="#eef3fb", stroke="#4a6fa5", size=12):
        """A rounded box with centred lines of text; the first line bold."""
        self.rect(x, y, w, h, fill=fill, stroke=stroke, width=1.2, rx=6)
        top = y + h / 2 - (len(lines) - 1) * (size + 2) / 2 + size * 0.35
        for k, s in enumerate(lines):
            self.text(x + w / 2, top + k * (size + 2), s, size=size if k == 0 else size - 1,
                      anchor="middle", weight="bold" if k == 0 else "normal")

    def write(self, path):
        head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{self.w}" height="{self.h}" '
                f'viewBox="0 0 {self.w} {self.h}" font-family="DejaVu Sans, Arial, sans-serif">\n'
                '<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" '
                'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
                '<path d="M 0 0 L 10 5 L 0 10 z" fill="#333"/></marker></defs>\n'
                f'<rect width="{self.w}" height="{self.h}" fill="white"/>\n')
        with open(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(head + "\n".join(self.items) + "\n</svg>\n")


def n(v):
    """A number as SVG text: at most 2 decimals, no trailing zeros."""
    s = f"{v:.2f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def esc(s):
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# ---- Data flow -----------------------------------------------------------------------------


def data_flow(path):
    s = Svg(980, 620, "rover-bench: the closed loop of one run, and where each part lives")
    s.text(490, 26, "One run of `rover-bench run` (bench/run/closed_loop.cc, ClosedLoop)",
           size=15, anchor="middle", weight="bold")
    # Setup row.
    s.box(20, 50, 190, 60, ["scenario.yaml", "scenarios/: LoadScenario", "(parse, check, expand)"])
    s.box(250, 50, 210, 60, ["sim/: Terrain", "heightfield + rocks", "(exact SurfaceHeight)"])
    s.box(500, 50, 220, 60, ["sim/: LoadScene", "MJCF + 2 heightfields,", "rover of models/rover.xml"])
    s.box(760, 50, 200, 60, ["sim/: ComputeGroundTruth", "hazard / rough / smooth,", "severity per cell"],
          fill="#fdf3e7", stroke="#b07a2a")
    s.line(210, 80, 248, 80, marker=True)
    s.line(460, 80, 498, 80, marker=True)
    s.path("M 355 110 L 355 130 L 860 130 L 860 112", marker=True)

    # The loop.
    s.rect(20, 150, 940, 330, fill="#fafafa", stroke="#999", rx=10, dash="6 4")
    s.text(34, 172, "every 2 ms physics step (Run: Control, Physics, Sense, Score)", size=13,
           weight="bold", color="#555")
    s.box(40, 190, 200, 70, ["Physics", "Rover::Step (MuJoCo mj_step),", "contacts, divergence"])
    s.box(290, 190, 220, 70, ["LiDAR (sim/lidar.cc)", "Lidar::FireSweeps: lasers due", "in the step, SceneCaster"])
    s.box(560, 190, 190, 70, ["Pose estimate", "PoseError: E * p", "(bench/run/pose_error.h)"])
    s.box(790, 190, 150, 70, ["TerrainMethod", "AddPoints", "(core/)"])
    s.line(240, 225, 288, 225, marker=True)
    s.line(510, 225, 558, 225, marker=True)
    s.line(750, 225, 788, 225, marker=True)
    s.text(292, 278, "cast on the LidarStage's threads; a batch of 10 steps", size=11,
           color="#555")
    s.text(292, 292, "reaches the map one batch (20 ms) later", size=11, color="#555")

    s.box(790, 310, 150, 70, ["each revolution", "Update, then", "ChangedSpeeds"])
    s.line(865, 260, 865, 308, marker=True)
    s.box(560, 310, 190, 70, ["CostGrid", "speed map (m/s, 0, NaN)", "+ driven ground"])
    s.line(790, 345, 752, 345, marker=True)
    s.box(290, 310, 220, 70, ["2 Hz: PathPlanner", "A* over time cost,", "inflation, shortcuts"])
    s.line(560, 345, 512, 345, marker=True)
    s.box(40, 310, 200, 70, ["20 Hz: Navigator::Control", "PathFollower (pure pursuit)", "SpeedGovernor, recovery"])
    s.line(290, 345, 242, 345, marker=True)
    s.path("M 140 310 L 140 262", marker=True)
    s.text(148, 283, "Rover::SetCommand", size=11, color="#555")
    s.text(148, 297, "(speed, curvature)", size=11, color="#555")
    s.text(655, 400, "(core/nav/)", size=11, anchor="middle", color="#555")

    s.box(40, 405, 470, 60, ["Score (true state)", "goal, timeout, stuck, tip-over; collisions, wheel strikes,",
                              "hazard cells entered, vibration"], fill="#fdf3e7", stroke="#b07a2a")
    s.path("M 860 130 L 968 130 L 968 440 L 512 440", marker=True, stroke="#b07a2a")
    s.text(964, 300, "truth", size=11, anchor="end", color="#b07a2a")

    # Outputs.
    s.box(40, 510, 280, 80, ["Finish: map quality", "Hazard(field) vs the truth: AUC,", "precision, recall, Spearman"],
          fill="#fdf3e7", stroke="#b07a2a")
    s.box(360, 510, 300, 80, ["bench/cli/run_command.cc", "run.json, trajectory.csv, events.csv,", "pictures (bench/report/)"],
          fill="#eef7ee", stroke="#4a8a4a")
    s.box(700, 510, 260, 80, ["summary.json / summary.md", "bench/score/summary.cc,", "statistics.cc; `check`"],
          fill="#eef7ee", stroke="#4a8a4a")
    s.path("M 275 465 L 275 500 L 180 500 L 180 508", marker=True)
    s.line(320, 550, 358, 550, marker=True)
    s.line(660, 550, 698, 550, marker=True)
    s.write(path)


# ---- Grid convention ---------------------------------------------------------------------


def grid_convention(path, nums):
    side = nums["chunk"]
    s = Svg(980, 600, "The grid: cell index, origin, cell centre, chunks and raster rows")
    s.text(490, 24, "The world grid (core/include/rover/core/grid_index.h, raster.h)", size=15,
           anchor="middle", weight="bold")

    # Panel A: cells around the origin.
    u = 60  # px per cell
    ox, oy = 180, 260  # pixel of the world origin
    s.text(30, 52, "A. Cells near the origin (cs = cell_size)", size=13, weight="bold")
    for i in range(-2, 2):
        for j in range(-2, 2):
            x0, y0 = ox + i * u, oy - (j + 1) * u
            fill = "#dfe9f7" if (i, j) == (0, 0) else "white"
            s.rect(x0, y0, u, u, fill=fill, stroke="#bbb")
    for i in range(-2, 2):
        for j in range(-2, 2):
            x0, y0 = ox + i * u, oy - (j + 1) * u
            s.text(x0 + u / 2, y0 + u / 2 - 6, f"({i}, {j})", size=11, anchor="middle")
            s.circle(x0 + u / 2, y0 + u / 2 + 8, 2.5, fill="#c0392b")
    # Half-open edges of cell (0, 0): closed west and south (solid), open east and north.
    s.line(ox, oy, ox + u, oy, stroke="#1f4e8c", width=3)
    s.line(ox, oy, ox, oy - u, stroke="#1f4e8c", width=3)
    s.line(ox + u, oy, ox + u, oy - u, stroke="#1f4e8c", width=2, dash="4 3")
    s.line(ox, oy - u, ox + u, oy - u, stroke="#1f4e8c", width=2, dash="4 3")
    # Axes.
    s.line(ox - 2.3 * u, oy, ox + 2.4 * u, oy, stroke="#333", width=1.2, marker=True)
    s.line(ox, oy + 0.4 * u, ox, oy - 2.4 * u, stroke="#333", width=1.2, marker=True)
    s.text(ox + 2.45 * u, oy + 4, "x (east), i", size=12)
    s.text(ox + 6, oy - 2.45 * u, "y (north), j", size=12)
    s.circle(ox, oy, 4, fill="#111")
    s.text(ox - 4, oy - 5, "(0, 0) m", size=11, anchor="end")
    # A dimension line over the top row: one cell is cs wide.
    s.line(ox, oy - 2 * u - 8, ox + u, oy - 2 * u - 8, stroke="#1f4e8c", width=1)
    s.line(ox, oy - 2 * u - 12, ox, oy - 2 * u - 4, stroke="#1f4e8c", width=1)
    s.line(ox + u, oy - 2 * u - 12, ox + u, oy - 2 * u - 4, stroke="#1f4e8c", width=1)
    s.text(ox + u / 2, oy - 2 * u - 13, "cs", size=11, anchor="middle", color="#1f4e8c")
    s.text(30, 420, "cell (i, j) covers [i cs, (i+1) cs) x [j cs, (j+1) cs): solid edges", size=11)
    s.text(30, 435, "belong to the cell, dashed ones to the next (AxisIndex = floor(v / cs),", size=11)
    s.text(30, 450, "corrected to the boundaries k cs as computed in double).", size=11)
    s.circle(36, 466, 2.5, fill="#c0392b")
    s.text(44, 470, "cell centre: ((i + 0.5) cs, (j + 0.5) cs) = CellCenter", size=11)
    s.text(30, 488, "Indices are signed 64-bit: the map is unbounded.", size=11)
    s.text(30, 503, "Cell-local sums: x, y from the centre; z from the cell's first point.", size=11)

    # Panel B: chunks.
    bx, by, cu = 470, 75, 8  # top-left pixel of the chunk panel, px per cell
    s.text(455, 52, f"B. Chunks of {side} x {side} cells, allocated where points fall", size=13,
           weight="bold")
    origin_x, origin_y = bx + side * cu, by + side * cu  # world (0, 0) in this panel
    for ci in (-1, 0, 1):
        for cj in (-1, 0):
            x0 = origin_x + ci * side * cu
            y0 = origin_y - (cj + 1) * side * cu
            allocated = (ci, cj) in ((-1, 0), (0, 0), (0, -1))
            s.rect(x0, y0, side * cu, side * cu, fill="#eef7ee" if allocated else "#f4f4f4",
                   stroke="#4a8a4a" if allocated else "#bbb", width=1.5 if allocated else 1,
                   dash=None if allocated else "4 3")
            s.text(x0 + side * cu / 2, y0 + side * cu / 2 + 4, f"chunk ({ci}, {cj})", size=11,
                   anchor="middle", color="#333" if allocated else "#999")
    s.circle(origin_x, origin_y, 4, fill="#111")
    s.text(origin_x + 6, origin_y - 6, "(0, 0) m", size=11)
    s.text(455, by + 2 * side * cu + 22,
           f"chunk (ci, cj) = (i >> {nums['chunk'].bit_length() - 1}, j >> "
           f"{nums['chunk'].bit_length() - 1}): floor division, also for negative i, j", size=11)
    s.text(455, by + 2 * side * cu + 37, "grey: never allocated (no point fell there); chunks "
           "live in a hash keyed by (ci, cj)", size=11)

    # Panel C: local offsets and raster rows.
    cx, cy, lu = 470, 415, 10
    s.text(455, 400, "C. Inside a chunk, and a raster", size=13, weight="bold")
    s.rect(cx, cy, side * lu, side * lu, fill="white", stroke="#4a8a4a", width=1.5)
    for k in range(1, side):
        s.line(cx + k * lu, cy, cx + k * lu, cy + side * lu, stroke="#ddd", width=0.6)
        s.line(cx, cy + k * lu, cx + side * lu, cy + k * lu, stroke="#ddd", width=0.6)
    s.rect(cx, cy + (side - 1) * lu, lu, lu, fill="#1f4e8c", stroke="none")
    s.rect(cx + (side - 1) * lu, cy, lu, lu, fill="#c0392b", stroke="none")
    s.text(cx + side * lu + 8, cy + side * lu - 2, f"offset 0: local (0, 0), south-west", size=11)
    s.text(cx + side * lu + 8, cy + 10,
           f"offset {side * side - 1}: local ({side - 1}, {side - 1}), north-east", size=11)
    s.text(cx + side * lu + 8, cy + 40, f"LocalOffset = local_j * {side} + local_i", size=11)
    s.text(cx + side * lu + 8, cy + 55, f"(row-major from the south; local = index & {side - 1})",
           size=11)
    s.text(cx + side * lu + 8, cy + 85, "A Raster over a CellBox is north-up:", size=11)
    s.text(cx + side * lu + 8, cy + 100, "row 0 = j_max - 1 (north), column 0 = i_min (west);",
           size=11)
    s.text(cx + side * lu + 8, cy + 115, "origin = (i_min cs, j_min cs), its lower-left corner",
           size=11)
    s.text(cx + side * lu + 8, cy + 130, "(map.json `origin`, the GeoTIFF's georeference).",
           size=11)
    s.write(path)


# ---- LiDAR geometry ----------------------------------------------------------------------


def lidar_geometry(path, nums):
    el = nums["elevations"]
    deg = [e * 180.0 / math.pi for e in el]
    firings, rate, dt, batch = nums["firings"], nums["rate"], nums["dt"], nums["batch"]
    s = Svg(980, 700, "The simulated HDL-32E: rings, rotation and what a revolution is")
    s.text(490, 24, "The simulated Velodyne HDL-32E (sim/lidar.cc)", size=15, anchor="middle",
           weight="bold")

    # Side view: the 32 rings over flat ground.
    s.text(20, 52, f"A. Side view: {len(el)} lasers, {deg[0]:.2f} to {deg[-1]:+.2f} deg", size=13,
           weight="bold")
    s.text(20, 70, f"ring r at ({deg[0]:.2f} + r x {(deg[1] - deg[0]):.5f}) deg: {len(el) - 1} "
           "equal steps; angles true, not exaggerated", size=11)
    gx, gy = 70, 300  # mast foot
    scale = 40.0  # px per metre
    mast = MAST_HEIGHT_M * scale
    s.line(30, gy, 600, gy, stroke="#8a6d3b", width=2)
    s.rect(gx - 30, gy - 22, 60, 14, fill="#ccc", stroke="#666")
    s.line(gx, gy - 22, gx, gy - mast, stroke="#666", width=3)
    s.circle(gx, gy - mast, 5, fill="#c0392b")
    s.text(gx - 8, gy - mast / 2, f"{MAST_HEIGHT_M:.1f} m", size=11, anchor="end")
    reach_px = 470
    for r, e in enumerate(el):
        x1, y1 = gx, gy - mast
        if e < 0:
            d = MAST_HEIGHT_M / math.tan(-e)
            if d * scale <= reach_px:
                x2, y2 = gx + d * scale, gy
            else:
                x2, y2 = gx + reach_px, y1 - reach_px * math.tan(e)
        else:
            x2, y2 = gx + reach_px, y1 - reach_px * math.tan(e)
        color = "#1f4e8c" if r == 0 else ("#c0392b" if r == len(el) - 1 else "#9ab")
        s.line(x1, y1, x2, y2, stroke=color, width=1.4 if r in (0, len(el) - 1) else 0.7)
    blind = MAST_HEIGHT_M / math.tan(-el[0])
    s.text(gx + blind * scale, gy + 16, f"ring 0 meets flat ground {blind:.2f} m from the mast",
           size=11, anchor="start", color="#1f4e8c")
    s.line(gx, gy + 26, gx + blind * scale, gy + 26, stroke="#1f4e8c", width=1, marker=True)
    s.text(gx + 2, gy + 40, "blind circle: counted as driven ground at the start (+ 1 m)", size=11,
           color="#1f4e8c")
    s.text(gx + reach_px + 4, gy - mast - reach_px * math.tan(el[-1]) + 4,
           f"ring {len(el) - 1}: {deg[-1]:+.2f} deg", size=11, color="#c0392b")
    s.text(30, 372, "ring = laser index ordered by elevation, 0 = lowest (scan.pcd `ring`, "
           "LidarPoint::ring)", size=11)

    # Top view: rotation.
    tx, ty, rr = 790, 200, 85
    s.text(655, 52, "B. Top view (sensor frame)", size=13, weight="bold")
    s.circle(tx, ty, rr, fill="#f7f9fc", stroke="#9ab")
    s.line(tx, ty, tx + rr + 30, ty, stroke="#333", width=1.2, marker=True)
    s.line(tx, ty, tx, ty - rr - 30, stroke="#333", width=1.2, marker=True)
    s.text(tx + rr + 6, ty + 18, "x (forward)", size=11)
    s.text(tx + 8, ty - rr - 22, "y (left)", size=11)
    a0, a1 = 0.2, 1.25
    s.path(f"M {n(tx + 0.75 * rr * math.cos(a0))} {n(ty - 0.75 * rr * math.sin(a0))} "
           f"A {n(0.75 * rr)} {n(0.75 * rr)} 0 0 0 {n(tx + 0.75 * rr * math.cos(a1))} "
           f"{n(ty - 0.75 * rr * math.sin(a1))}", stroke="#c0392b", width=2, marker=True)
    s.text(tx, ty + 30, "azimuth = 2 pi rate_hz t", size=11, anchor="middle", color="#c0392b")
    s.text(655, ty + rr + 40, "counter-clockwise seen from above, from x towards y;", size=11)
    s.text(655, ty + rr + 55, f"{firings} firings per revolution ({360.0 / firings:.3f} deg apart);",
           size=11)
    s.text(655, ty + rr + 70, "the sensor pose is interpolated over each physics step", size=11)
    s.text(655, ty + rr + 85, "(position linearly, rotation by slerp): motion distortion.", size=11)

    # Timeline.
    rev_s = 1.0 / rate
    firing_s = rev_s / firings
    per_step = dt / firing_s
    s.text(20, 420, f"C. Time: one revolution = 1 / rate_hz = {rev_s:.2f} s = {firings} firings x "
           f"{len(el)} lasers = {firings * len(el):,} rays", size=13, weight="bold")
    lx, lw, ly = 40, 900, 470
    s.line(lx, ly, lx + lw, ly, stroke="#333", width=1.2)
    s.text(lx, ly - 34, "physics steps", size=11, color="#555")
    total = 0.25  # seconds shown
    px = lw / total
    k = 0
    while k * dt <= total + 1e-12:
        x = lx + k * dt * px
        s.line(x, ly - 6, x, ly + 6, stroke="#aaa", width=0.6)
        k += 1
    k = 0
    while k * batch <= total + 1e-12:
        x = lx + k * batch * px
        s.line(x, ly - 14, x, ly + 14, stroke="#4a8a4a", width=1.2)
        k += 1
    k = 0
    while k * rev_s <= total + 1e-12:
        x = lx + k * rev_s * px
        s.line(x, ly - 26, x, ly + 26, stroke="#c0392b", width=2.5)
        s.text(x, ly + 42, f"t = {k * rev_s:.1f} s", size=11, anchor="middle", color="#c0392b")
        k += 1
    s.text(lx + lw, ly + 42, f"{total:.2f} s", size=11, anchor="end")
    s.text(40, 540, f"grey ticks: physics steps of {dt * 1000:.0f} ms, each firing the lasers due in it "
           f"({per_step:.1f} firings, {per_step * len(el):.0f} rays)", size=11)
    s.text(40, 556, f"green: LiDAR batches of {batch * 1000:.0f} ms ({batch / dt:.0f} steps), cast "
           "together; their points reach the map one batch later", size=11, color="#2e6b2e")
    s.text(40, 572, "red: revolution boundaries. Revolution index = floor(t rate_hz); the first step "
           "that ends in a new revolution", size=11, color="#a02a1e")
    s.text(40, 588, "makes the map Update and the navigator's speed cells change (MapStep); PTA's "
           "scan = floor(t / scan_period).", size=11, color="#a02a1e")
    s.text(40, 616, f"Within a firing k, laser r fires at k / ({rate:.0f} x {firings}) s + r x "
           f"(firing period / {len(el)}): ring 0 first. Each point keeps its own time t.", size=11)
    s.text(40, 632, "Range noise: Gaussian, standard deviation lidar.range_noise, drawn from (seed, "
           "firing, ring) only, so the scan", size=11)
    s.text(40, 648, "does not depend on the step size, the batching or the thread count. A ray that "
           "hits nothing within max_range gives no point.", size=11)
    s.write(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "img"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    nums = code_numbers()
    data_flow(os.path.join(args.out, "data_flow.svg"))
    grid_convention(os.path.join(args.out, "grid.svg"), nums)
    lidar_geometry(os.path.join(args.out, "lidar.svg"), nums)


if __name__ == "__main__":
    main()
