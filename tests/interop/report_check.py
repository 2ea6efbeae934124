"""Opens each report.html in Debian's headless Chromium (Playwright, never a downloaded browser) and
checks what a reader would see:

- no console error, no page error, no request leaving the machine (no http(s) URL at view time),
  no element with an http(s) src= or href=;
- every plot div drew (`.js-plotly-plot`, its `_fullLayout` set), its `data` holds the expected trace
  names, and as many trace groups (`.scatterlayer .trace`, `.barlayer .trace`) as it has traces
  with data;
- a mouse moved onto a data point of each figure brings up a hover label (for the Campbell diagram:
  "r/min", "Hz" and "ζ" in it);
- a screenshot (report.png beside report.html) is not blank: many distinct colours, not all white.

Usage: report_check.py KIND=DIR ... (KIND: campbell, response, uq, replay, calibrate, demo, raw)
"""

import os
import sys
import time

from PIL import Image
from playwright.sync_api import sync_playwright

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")

# Trace names every report of a kind must have (a name ending in "*" is a prefix).
EXPECTED = {
    "campbell": ["excitation 1X", "mode curves", "critical speed", "* whirl"],
    "response": ["node 11 x"],
    "uq": ["PCE interval bounds", "MC min–max*", "PCE mean", "MC mean", "deterministic"],
    "replay": ["predicted band", "alarm threshold", "measured", "alarm raised", "predicted band (surrogate*"],
    "demo": ["predicted band", "alarm threshold", "measured", "alarm raised"],
    "raw": ["acceptance region*", "blocks, at the reference speed", "blocks from the first vector alert", "the baseline"],
    "calibrate": [
        "prior band (configured boxes)",
        "calibrated band (posterior predictive)",
        "measured samples",
        "bin means",
        "prior range",
        "posterior draws",
        "walker 1",
    ],
}
# What a hover label must say, per kind (on the figure named first).
HOVER_WORDS = {
    "campbell": ["r/min", "Hz", "ζ"],
    "response": ["r/min", "µm"],
    "replay": ["s", "r/min", "µm"],
    "demo": ["s", "r/min", "µm"],
    "calibrate": ["r/min", "µm"],
    "raw": ["s", "µm", "°"],
}
# The trace the mouse goes to, per kind; elsewhere the last trace with data.
HOVER_TRACE = {
    "campbell": "critical speed",
    "replay": "measured",
    "demo": "measured",
    "raw": "blocks, at the reference speed",
}


def fail(msg):
    print(f"report_check: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def has_name(names, want):
    if want.endswith("*"):
        return any(n.startswith(want[:-1]) for n in names)
    if want.startswith("*"):
        return any(n.endswith(want[1:]) for n in names)
    return want in names


def not_blank(png):
    """Distinct colours and the share of non-white pixels of a screenshot."""
    img = Image.open(png).convert("RGB")
    small = img.resize((img.width // 2, img.height // 2))
    colours = small.getcolors(maxcolors=1 << 20) or []
    pixels = small.width * small.height
    white = sum(n for n, c in colours if min(c) >= 250)
    return len(colours), 1.0 - white / pixels, img.size


# The trace whose middle data point the mouse goes to: the one named `want` if it has data, else
# the last one with finite points.
HOVER_TARGET_JS = """
([div, want]) => {
  const fl = div._fullLayout;
  const traces = div._fullData;
  const order = [...traces.keys()].reverse();
  order.sort((a, b) => (traces[b].name === want) - (traces[a].name === want));
  for (const i of order) {
    const t = traces[i];
    if (t.visible !== true || !t.x || !t.y) continue;
    const ok = [];
    for (let k = 0; k < t.x.length; k++) {
      if (Number.isFinite(t.x[k]) && Number.isFinite(t.y[k]) && (fl[t.yaxis.replace('y', 'yaxis')].type !== 'log' || t.y[k] > 0)) ok.push(k);
    }
    if (!ok.length) continue;
    const k = ok[Math.floor(ok.length / 2)];
    const xa = fl[t.xaxis.replace('x', 'xaxis')], ya = fl[t.yaxis.replace('y', 'yaxis')];
    const r = div.getBoundingClientRect();
    return {trace: t.name, x: r.left + xa._offset + xa.c2p(t.x[k]), y: r.top + ya._offset + ya.c2p(t.y[k])};
  }
  return null;
}
"""


def check(browser, kind, folder):
    t0 = time.time()
    path = os.path.abspath(os.path.join(folder, "report.html"))
    if not os.path.isfile(path):
        fail(f"{kind}: no {path}")
    size = os.path.getsize(path)
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors, remote = [], []
    page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.on(
        "request",
        lambda r: remote.append(r.url) if not r.url.startswith(("file:", "data:", "blob:", "about:")) else None,
    )
    page.goto("file://" + path, wait_until="load")
    n_divs = page.eval_on_selector_all(".plotly-graph-div", "d => d.length")
    if n_divs == 0:
        fail(f"{kind}: no plot div")
    page.wait_for_function(
        "n => document.querySelectorAll('.js-plotly-plot').length === n && "
        "[...document.querySelectorAll('.js-plotly-plot')].every(d => d._fullLayout)",
        arg=n_divs,
        timeout=30_000,
    )
    # The page refits its charts on load; wait for that before measuring anything.
    page.evaluate("Promise.all([...document.querySelectorAll('.js-plotly-plot')].map(d => Plotly.Plots.resize(d)))")
    external = page.eval_on_selector_all(
        "[src], [href]",
        "els => els.map(e => e.getAttribute('src') || e.getAttribute('href')).filter(u => /^https?:/i.test(u))",
    )
    if external:
        fail(f"{kind}: elements with external src/href: {external[:5]}")
    figures = page.eval_on_selector_all(
        ".js-plotly-plot",
        """divs => divs.map(d => ({
            id: d.id,
            names: d.data.map(t => t.name),
            nonempty: d._fullData.filter(t => t.visible === true && (t.x || []).some(Number.isFinite)).length,
            drawn: d.querySelectorAll('.scatterlayer .trace, .barlayer .trace').length,
            paths: d.querySelectorAll('.scatterlayer path, .barlayer path').length,
        }))""",
    )
    names = [n for f in figures for n in f["names"]]
    for want in EXPECTED.get(kind, []):
        if not has_name(names, want):
            fail(f"{kind}: no trace named {want!r} (traces: {sorted(set(names))})")
    traces = 0
    for f in figures:
        if f["drawn"] != f["nonempty"] or f["nonempty"] == 0 or f["paths"] == 0:
            fail(
                f"{kind}: {f['id']} drew {f['drawn']} trace groups, {f['paths']} paths for "
                f"{f['nonempty']} traces with data ({len(f['names'])} in all)"
            )
        traces += f["drawn"]
    hovers = []
    for i, f in enumerate(figures):
        div = page.locator(f"#{f['id']}")
        div.scroll_into_view_if_needed()
        target = page.evaluate(HOVER_TARGET_JS, [div.element_handle(), HOVER_TRACE.get(kind, "")])
        if target is None:
            fail(f"{kind}: {f['id']} has no point to hover")
        page.mouse.move(target["x"], target["y"])
        label = div.locator(".hoverlayer .hovertext")
        try:
            label.first.wait_for(timeout=3000)
        except Exception:
            fail(f"{kind}: {f['id']}: no hover label over a point of {target['trace']!r}")
        text = " ".join(label.all_text_contents())
        if i == 0:
            for w in HOVER_WORDS.get(kind, []):
                if w not in text:
                    fail(f"{kind}: hover label {text!r} lacks {w!r}")
        hovers.append(text)
        page.mouse.move(0, 0)
    page.evaluate("window.scrollTo(0, 0)")
    png = os.path.join(folder, "report.png")
    page.screenshot(path=png)
    colours, ink, dims = not_blank(png)
    if colours < 50 or ink < 0.03:
        fail(f"{kind}: blank screenshot {png}: {colours} colours, {100 * ink:.1f} % not white")
    if errors:
        fail(f"{kind}: " + "; ".join(errors[:5]))
    if remote:
        fail(f"{kind}: requests off the machine: {remote[:5]}")
    page.close()
    first = hovers[0].replace("\n", " ")[:60]
    print(
        f"report_check: {kind}: {size} bytes, {len(figures)} figure(s), {traces} traces drawn, "
        f"hover ok ({first!r}), screenshot {dims[0]}x{dims[1]} {colours} colours {100 * ink:.0f} % ink, "
        f"{time.time() - t0:.1f} s"
    )


def main():
    args = sys.argv[1:]
    if not args:
        fail("usage: report_check.py KIND=DIR ...")
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
        )
        for a in args:
            kind, _, folder = a.partition("=")
            check(browser, kind, folder)
        browser.close()
    print(f"report_check: ok ({len(args)} reports)")


if __name__ == "__main__":
    main()
