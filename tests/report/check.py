"""Open an HTML report in headless Chromium and check it.

usage: check.py REPORT.html SCREENSHOT.png

Fails (exit 1) when the page logs a console error or warning, throws,
fails to load or loads any resource at all (a report fetches nothing), has
no learning curve or no policy map, or has a figure whose SVG draws
nothing. Takes a screenshot of the page. Prints one line per problem.

The checks run in a probe script added to a copy of the page, whose result
is read back from the DOM that Chromium dumps: Chromium's own log does not
tell a console error from a console log.
"""
import json
import os
import re
import subprocess
import sys
import tempfile

FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--mute-audio",
]
DEADLINE = 60  # seconds per Chromium run

HOOK = """<script id="carrot-probe-hook">
window.__carrotProblems = [];
(function () {
  var p = window.__carrotProblems;
  ['error', 'warn'].forEach(function (level) {
    var orig = console[level];
    console[level] = function () {
      p.push('console.' + level + ': ' + Array.prototype.join.call(arguments, ' '));
      return orig.apply(console, arguments);
    };
  });
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) p.push('failed to load ' + (t.src || t.href));
    else p.push('uncaught: ' + e.message);
  }, true);
  window.addEventListener('unhandledrejection', function (e) { p.push('unhandled rejection: ' + e.reason); });
})();
</script>"""

PROBE = """<script id="carrot-probe-run">
(function () {
  var p = window.__carrotProblems, figs = [];
  var all = document.querySelectorAll('figure.carrot-figure');
  for (var i = 0; i < all.length; i++) {
    var f = all[i], svg = f.querySelector('svg'), kind = f.getAttribute('data-kind');
    if (!svg) { p.push('figure ' + i + ' (' + kind + ') has no svg'); continue; }
    var box = svg.getBoundingClientRect();
    var shapes = svg.querySelectorAll('rect,path,polyline,polygon,line,circle');
    var drawn = 0;
    for (var j = 0; j < shapes.length; j++) {
      var b = shapes[j].getBBox();
      if (b.width > 0 || b.height > 0) drawn++;
    }
    var text = (svg.textContent || '').trim().length;
    figs.push({kind: kind, width: box.width, height: box.height, shapes: drawn, text: text});
    if (box.width < 50 || box.height < 50) p.push('figure ' + i + ' (' + kind + ') is ' + box.width + 'x' + box.height + ' px');
    if (drawn < 10) p.push('figure ' + i + ' (' + kind + ') draws ' + drawn + ' shapes');
    if (text === 0) p.push('figure ' + i + ' (' + kind + ') has no text');
  }
  ['learning-curve', 'policy-map'].forEach(function (k) {
    if (!document.querySelector('figure.carrot-figure[data-kind="' + k + '"] svg')) p.push('no ' + k + ' figure');
  });
  var links = document.querySelectorAll('a[href^="#"]');
  for (var i = 0; i < links.length; i++) {
    var id = links[i].getAttribute('href').slice(1);
    if (!document.getElementById(id)) p.push('link to missing section #' + id);
  }
  var res = performance.getEntriesByType('resource');
  for (var i = 0; i < res.length; i++) p.push('fetched ' + res[i].name);
  var out = document.createElement('pre');
  out.id = 'carrot-probe-result';
  out.textContent = JSON.stringify({problems: p, figures: figs});
  document.body.appendChild(out);
})();
</script>"""


def chromium(args, profile):
    cmd = ["chromium", *FLAGS, "--user-data-dir=" + profile, *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=DEADLINE)


def main():
    report, shot = sys.argv[1], sys.argv[2]
    html = open(report, encoding="utf-8").read()
    problems = []
    if "<head>" not in html or "</body>" not in html:
        print("FAIL: not a full HTML page")
        return 1
    probed = html.replace("<head>", "<head>" + HOOK, 1)
    probed = probed[: probed.rindex("</body>")] + PROBE + probed[probed.rindex("</body>"):]
    with tempfile.TemporaryDirectory() as tmp:
        page = os.path.join(tmp, "probed.html")
        with open(page, "w", encoding="utf-8") as f:
            f.write(probed)
        url = "file://" + page
        run = chromium(["--enable-logging=stderr", "--v=0", "--virtual-time-budget=3000", "--dump-dom", url],
                       os.path.join(tmp, "profile-dom"))
        # the page's own uncaught errors, as Chromium logs them
        for line in run.stderr.splitlines():
            if ":CONSOLE" in line and "Uncaught" in line:
                problems.append("console: " + line.split("] ", 1)[-1])
        m = re.search(r'<pre id="carrot-probe-result">(.*?)</pre>', run.stdout, re.S)
        if run.returncode != 0 or not m:
            problems.append("chromium exit %d, no probe result; stderr tail: %s"
                            % (run.returncode, run.stderr[-500:]))
            figures = []
        else:
            text = m.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", '"').replace("&amp;", "&")
            result = json.loads(text)
            problems += result["problems"]
            figures = result["figures"]
        # the screenshot is of the report as written, without the probe
        shot_run = chromium(["--window-size=1280,4000", "--screenshot=" + os.path.abspath(shot),
                             "file://" + os.path.abspath(report)], os.path.join(tmp, "profile-shot"))
        if shot_run.returncode != 0 or not os.path.exists(shot) or os.path.getsize(shot) < 10_000:
            problems.append("no screenshot (chromium exit %d)" % shot_run.returncode)
    for f in figures:
        print("figure %-15s %5.0fx%-5.0f px, %4d shapes, %4d characters of text"
              % (f["kind"], f["width"], f["height"], f["shapes"], f["text"]))
    for p in problems:
        print("problem: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
