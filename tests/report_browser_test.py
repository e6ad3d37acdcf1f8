#!/usr/bin/env python3
"""The report (index.html) in a real browser: headless Chromium opens it from disk.

Runs a small suite (2 methods x 2 seeds on a short flat course), puts a 2 s test video in one
run directory, runs `rover-bench report`, then checks with Chromium:
  - the DOM (--dump-dom) has exactly one row of the run table per run of summary.json;
  - every href and src of the page names a file that exists (or an id of the page), and the
    page names no http(s) URL, no external script, style or font;
  - a screenshot (--screenshot) is not blank: decoded here (zlib + struct), its pixels vary;
  - the sort script works: a probe copy of the page clicks column heads and writes the order
    it finds into the DOM, compared with the order of the summary's own numbers; the run
    filter hides the rows it should;
  - the <video> element loads the video and reports its duration (2 s).
Before all that, each check is run on a planted fault (a row removed, a link to a missing file,
an http URL, a blank picture, a wrong order, no video duration) and must fail on it.

Usage: report_browser_test.py ROVER_BENCH SOURCE_DIR WORK_DIR
"""
import html.parser
import json
import re
import resource
import shutil
import struct
import subprocess
import sys
import time
import urllib.parse
import zlib
from pathlib import Path

CHROMIUM_FLAGS = ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run',
                  '--hide-scrollbars', '--mute-audio']


class Page(html.parser.HTMLParser):
    """The parts of a page the checks look at."""

    def __init__(self, text):
        super().__init__(convert_charrefs=True)
        self.ids = set()
        self.links = []        # (tag, attribute, value)
        self.scripts = []      # attributes of each <script>
        self.run_rows = []     # texts of the cells of each row of #runs-table's body
        self.probe = None      # text of <pre id="probe-result">
        self._table = None     # id of the table being read
        self._in_body = False
        self._row = None
        self._cell = None
        self._pre = None
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if 'id' in a:
            self.ids.add(a['id'])
        for name in ('href', 'src'):
            if name in a:
                self.links.append((tag, name, a[name]))
        if tag == 'script':
            self.scripts.append(a)
        if tag == 'table':
            self._table = a.get('id')
        elif tag == 'tbody' and self._table == 'runs-table':
            self._in_body = True
        elif tag == 'tr' and self._in_body:
            self._row = []
        elif tag == 'td' and self._row is not None:
            self._cell = ''
        elif tag == 'pre' and a.get('id') == 'probe-result':
            self._pre = ''

    def handle_endtag(self, tag):
        if tag == 'td' and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == 'tr' and self._row is not None:
            self.run_rows.append(self._row)
            self._row = None
        elif tag == 'tbody':
            self._in_body = False
        elif tag == 'table':
            self._table = None
        elif tag == 'pre' and self._pre is not None:
            self.probe = self._pre
            self._pre = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        if self._pre is not None:
            self._pre += data


STEPS = []  # (command, wall seconds, CPU seconds)


def run(cmd, label=None, **kw):
    start, cpu = time.monotonic(), resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    except subprocess.TimeoutExpired:
        sys.exit(f'FAIL: {" ".join(map(str, cmd))} did not end in 600 s')
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    STEPS.append((label or Path(str(cmd[0])).name + ' ' + str(cmd[1]), time.monotonic() - start,
                  after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime))
    if r.returncode != 0:
        sys.exit(f'FAIL: {" ".join(map(str, cmd))} exited {r.returncode}\n{r.stdout}{r.stderr}')
    return r.stdout


def chromium(profile, *args):
    exe = shutil.which('chromium') or shutil.which('chromium-browser')
    if exe is None:
        sys.exit('FAIL: chromium is not installed (./setup.sh --deps installs it)')
    return run([exe, *CHROMIUM_FLAGS, f'--user-data-dir={profile}', *args],
               label='chromium ' + ' '.join(a for a in args if a.startswith('--')))


# --- The checks: each returns a list of failures (empty: passed). ---

def check_rows(page, summary):
    """One row per run of the summary: (scenario, seed, method, status) as a multiset."""
    want = sorted((r['scenario'], str(r['seed']), r['method'], r['outcome']['status'])
                  for r in summary['runs'])
    got = sorted(tuple(row[:4]) for row in page.run_rows)
    if got != want:
        return [f'run rows {got} are not the summary\'s runs {want}']
    return []


def check_links(page, directory):
    """Every href / src: an id of the page, or a file under `directory` that exists."""
    failures = []
    for tag, attr, value in page.links:
        if value.startswith('#'):
            if value[1:] not in page.ids:
                failures.append(f'<{tag} {attr}="{value}">: no element has that id')
            continue
        parsed = urllib.parse.urlsplit(value)
        if parsed.scheme or parsed.netloc:
            failures.append(f'<{tag} {attr}="{value}">: not a relative path')
            continue
        path = directory / urllib.parse.unquote(parsed.path)
        if not path.is_file():
            failures.append(f'<{tag} {attr}="{value}">: {path} does not exist')
    if not page.links:
        failures.append('the page links nothing')
    return failures


def check_offline(text, page):
    """Nothing from the network: no http(s) URL, no external script, no url() or @import."""
    failures = []
    for pattern in (r'https?://', r'url\(', r'@import', r'@font-face', r'\s(?:href|src)="//'):
        m = re.search(pattern, text, re.IGNORECASE)
        if m:
            failures.append(f'the page has {m.group(0)!r} at {m.start()}')
    if any('src' in s for s in page.scripts):
        failures.append('the page loads a script file')
    return failures


def decode_png(data):
    """(width, height, channels, rows) of an 8-bit RGB or RGBA PNG: rows of bytes."""
    if data[:8] != b'\x89PNG\r\n\x1a\n':
        raise ValueError('not a PNG')
    pos, idat, width = 8, b'', 0
    while pos < len(data):
        length, kind = struct.unpack('>I4s', data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b'IHDR':
            width, height, depth, color, _, _, interlace = struct.unpack('>IIBBBBB', body)
            if depth != 8 or color not in (2, 6) or interlace:
                raise ValueError(f'PNG depth {depth} colour type {color} interlace {interlace}')
            channels = 3 if color == 2 else 4
        elif kind == b'IDAT':
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        kind, cur = line[0], bytearray(line[1:])
        for i in range(stride if kind else 0):  # filter 0: the bytes as they are
            left = cur[i - channels] if i >= channels else 0
            up = previous[i]
            upleft = previous[i - channels] if i >= channels else 0
            if kind == 1:
                cur[i] = (cur[i] + left) & 255
            elif kind == 2:
                cur[i] = (cur[i] + up) & 255
            elif kind == 3:
                cur[i] = (cur[i] + (left + up) // 2) & 255
            elif kind == 4:
                p = left + up - upleft
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - upleft)
                pred = left if pa <= pb and pa <= pc else up if pb <= pc else upleft
                cur[i] = (cur[i] + pred) & 255
        rows.append(cur)
        previous = cur
    return width, height, channels, rows


def check_not_blank(png, min_width):
    """The picture has the window's width, and beyond its commonest colour (the background)
    at least 5% of its pixels and 50 distinct colours (text, tables, the header)."""
    try:
        width, _, channels, rows = decode_png(png)
    except (ValueError, zlib.error, struct.error) as e:
        return [f'the screenshot does not decode: {e}']
    counts = {}
    step = 2 * channels  # every other pixel of every other row
    for row in rows[::2]:
        for px in zip(row[0::step], row[1::step], row[2::step]):
            counts[px] = counts.get(px, 0) + 1
    total = sum(counts.values())
    background = max(counts.values())
    failures = []
    if width < min_width:
        failures.append(f'the screenshot is {width} px wide, expected {min_width}')
    if (total - background) / total < 0.05:
        failures.append(f'the screenshot is blank: {background} of {total} pixels are one colour')
    if len(counts) < 50:
        failures.append(f'the screenshot has only {len(counts)} colours')
    return failures


def check_probe(probe, summary):
    """The orders the probe found after its clicks, against the summary's own numbers."""
    if probe is None:
        return ['the probe wrote no result (its script did not run to the end)']
    try:
        got = json.loads(probe)
    except json.JSONDecodeError:
        return [f'the probe wrote {probe!r}, not JSON']
    failures = []
    times = sorted(r['outcome']['time_s'] for r in summary['runs'])
    if got.get('time_asc') != times:
        failures.append(f'runs sorted by time: {got.get("time_asc")}, expected {times}')
    if got.get('time_desc') != times[::-1]:
        failures.append(f'runs sorted by time again: {got.get("time_desc")}, expected '
                        f'{times[::-1]}')
    methods = sorted(r['method'] for r in summary['runs'])
    if got.get('method_asc') != methods:
        failures.append(f'runs sorted by method: {got.get("method_asc")}, expected {methods}')
    first = summary['statistics']['per_method'][0]['scenario']
    means = sorted(e['metrics']['time_s']['mean'] for e in summary['statistics']['per_method']
                   if e['scenario'] == first)
    if got.get('stats_time_asc') != means:
        failures.append(f'statistics sorted by time: {got.get("stats_time_asc")}, expected '
                        f'{means}')
    blind = sum(r['method'] == 'blind' for r in summary['runs'])
    if got.get('filter_shown') != blind:
        failures.append(f'the filter "blind" shows {got.get("filter_shown")} rows, expected '
                        f'{blind}')
    durations = got.get('video_durations')
    if not durations or any(not isinstance(d, (int, float)) or abs(d - 2.0) > 0.2
                            for d in durations):
        failures.append(f'video durations {durations}, expected [2.0] (the 2 s test video)')
    return failures


# Injected at the end of a copy of the page: clicks heads, reads the orders, waits for the
# videos' metadata, writes everything into <pre id="probe-result">.
PROBE = r'''
<pre id="probe-result-pending"></pre>
<script>
(function () {
  function head(table, text) {
    return Array.prototype.find.call(table.tHead.rows[0].cells,
                                     function (th) { return th.textContent === text; });
  }
  function column(table, th, numeric) {
    var k = Array.prototype.indexOf.call(th.parentNode.cells, th);
    return Array.prototype.map.call(table.tBodies[0].rows, function (r) {
      var td = r.cells[k];
      if (!numeric) return td.textContent;
      var v = td.getAttribute('data-v'), x = parseFloat(v === null ? td.textContent : v);
      return isNaN(x) ? null : x;
    });
  }
  var out = {};
  var runs = document.getElementById('runs-table');
  var time = head(runs, 'time, s');
  time.click(); out.time_asc = column(runs, time, true);
  time.click(); out.time_desc = column(runs, time, true);
  var method = head(runs, 'method');
  method.click(); out.method_asc = column(runs, method, false);
  var stats = document.querySelector('#statistics table');
  var mean = head(stats, 'time, s (goal runs)');
  mean.click(); out.stats_time_asc = column(stats, mean, true);
  var filter = document.getElementById('run-filter');
  filter.value = 'blind';
  filter.dispatchEvent(new Event('input'));
  out.filter_shown = Array.prototype.filter.call(runs.tBodies[0].rows,
                                                 function (r) { return !r.hidden; }).length;
  var videos = Array.prototype.slice.call(document.querySelectorAll('video'));
  out.video_durations = [];
  function finish() {
    if (out.video_durations.length < videos.length) return;
    var pre = document.getElementById('probe-result-pending');
    pre.id = 'probe-result';
    pre.textContent = JSON.stringify(out);
  }
  videos.forEach(function (v) {
    function done() { out.video_durations.push(v.duration); finish(); }
    if (v.readyState >= 1) done(); else v.addEventListener('loadedmetadata', done);
    v.addEventListener('error', function () { out.video_durations.push('error'); finish(); },
                       true);
  });
  finish();
})();
</script>
'''


def self_check(index_text, page, summary, directory, screenshot, probe):
    """Each check fails on a planted fault; returns the faults a check missed."""
    missed = []
    def probe_with(**changes):
        got = json.loads(probe)
        got.update(changes)
        return json.dumps(got)
    found = json.loads(probe)
    first_row = re.search(r'<tr id="run-\d+">.*?</tr>\n', index_text, re.S)
    faults = {
        'a run row removed': lambda: check_rows(Page(index_text.replace(first_row.group(0), '', 1)),
                                                 summary),
        'a row added': lambda: check_rows(
            Page(index_text.replace(first_row.group(0), first_row.group(0) * 2, 1)), summary),
        'a link to a missing file': lambda: check_links(
            Page(index_text.replace('</main>', '<a href="nothing/here.png">x</a></main>')),
            directory),
        'a link to a missing id': lambda: check_links(
            Page(index_text.replace('</main>', '<a href="#nowhere">x</a></main>')), directory),
        'an http URL': lambda: check_offline(
            index_text.replace('</main>', '<img src="http://example.com/a.png"></main>'), page),
        'an external script': lambda: check_offline(
            index_text.replace('</main>', '<script src="x.js"></script></main>'),
            Page(index_text.replace('</main>', '<script src="x.js"></script></main>'))),
        'a blank screenshot': lambda: check_not_blank(blank_png(1400, 40), 1400),
        'a narrow screenshot': lambda: check_not_blank(screenshot, 10 ** 5),
        'no probe result': lambda: check_probe(None, summary),
        'runs not sorted': lambda: check_probe(
            probe_with(time_asc=found['time_asc'][::-1]), summary),
        'statistics not sorted': lambda: check_probe(
            probe_with(stats_time_asc=found['stats_time_asc'][::-1]), summary),
        'the filter not applied': lambda: check_probe(
            probe_with(filter_shown=len(summary['runs'])), summary),
        'no video duration': lambda: check_probe(probe_with(video_durations=['error']), summary),
    }
    for name, check in faults.items():
        if not check():
            missed.append(name)
    return missed


def blank_png(width, height):
    raw = b''.join(b'\x00' + b'\xff' * (3 * width) for _ in range(height))
    def chunk(kind, body):
        return (struct.pack('>I', len(body)) + kind + body +
                struct.pack('>I', zlib.crc32(kind + body) & 0xffffffff))
    return (b'\x89PNG\r\n\x1a\n' +
            chunk(b'IHDR', struct.pack('>IIBBBBB', width, height, 8, 2, 0, 0, 0)) +
            chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))


def main():
    exe, src, work = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve(), Path(sys.argv[3])
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    suite = work / 'suite.yaml'
    flat = src / 'scenarios' / 'ci' / 'ci_flat_straight.yaml'
    suite.write_text(
        'version: 1\nname: browser\nruns:\n'
        f'  - {{scenario: {flat}, methods: [roughness, blind], seeds: [1, 2],\n'
        '     set: {mission.waypoints: [[-4, 0]], mission.timeout: 15}}\n')
    out = work / 'out'
    run([exe, 'suite', suite, '--jobs', '2', '--quiet', '--out', out])
    summary = json.loads((out / 'summary.json').read_text())
    failures = []
    if not (out / 'index.html').is_file():
        failures.append('suite wrote no index.html')
    else:
        failures += [f'suite\'s page: {f}' for f in
                     check_rows(Page((out / 'index.html').read_text()), summary)]

    # A video in one run directory (`run --video` writes run.webm or run.mp4 there).
    world = Path(summary['runs'][0]['dir'])
    video = out / world / 'run.webm'
    run(['ffmpeg', '-loglevel', 'error', '-y', '-f', 'lavfi', '-i',
         'testsrc=duration=2:size=320x240:rate=10', '-c:v', 'libvpx-vp9', '-b:v', '200k', video])
    run([exe, 'report', out, '--quiet'])
    index = out / 'index.html'
    text = index.read_text()
    url = index.resolve().as_uri()
    profile = work / 'chromium-profile'

    dom = Page(chromium(profile, '--dump-dom', url))
    failures += check_rows(dom, summary)
    failures += check_links(dom, out)
    failures += check_links(Page(text), out)
    failures += check_offline(text, Page(text))
    if not any(tag == 'source' and v.endswith('run.webm') for tag, _, v in dom.links):
        failures.append('the page does not embed run.webm')

    shot = work / 'screenshot.png'
    chromium(profile, f'--screenshot={shot}', '--window-size=1400,1000', url)
    failures += check_not_blank(shot.read_bytes(), 1400)

    probe = out / 'probe.html'
    probe.write_text(text.replace('</body>', PROBE + '</body>'))
    probed = Page(chromium(profile, '--virtual-time-budget=10000', '--dump-dom',
                           probe.resolve().as_uri()))
    failures += check_probe(probed.probe, summary)

    missed = self_check(text, Page(text), summary, out, shot.read_bytes(),
                        probed.probe or '{}')
    failures += [f'the check did not catch a planted fault: {m}' for m in missed]

    for step, wall, cpu in STEPS:
        print(f'{step}: {wall:.1f} s wall, {cpu:.1f} s CPU')
    if failures:
        print('FAIL:\n  ' + '\n  '.join(failures))
        return 1
    print(f'OK: {len(summary["runs"])} runs in the DOM, {len(dom.links)} links on disk, '
          f'screenshot not blank, sort, filter and video work in {probed.probe}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
