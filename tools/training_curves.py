#!/usr/bin/env python3
"""Learning curves of a tools/train_unihm.py run as one self-contained HTML page (inline SVG, no
plotting package): the LFQ-VAE's reconstruction RMSE and codes used per epoch, then phase 2's token
cross-entropy, token accuracy and x0 MSE per epoch.

    /usr/bin/python3 tools/training_curves.py model/weights/logs/unihm_synthetic.log --out curves.html

tools/train_unihm.py writes its log and this page next to each other at the end of a run.
"""
import argparse
import html
import pathlib
import re
import sys

VAE = re.compile(r"^vae epoch (\d+)/\d+ .*rec_rmse ([\d.]+) rad .*codes_used (\d+)")
SEQ = re.compile(r"^epoch (\d+)/\d+ token_ce ([\d.]+) x0_mse ([\d.]+) token_acc ([\d.]+)")


def parse_log(text):
    """{series name: [(epoch, value), ...]} of the per-epoch lines of a training log."""
    out = {"VAE reconstruction RMSE (rad)": [], "VAE codes used": [], "token cross-entropy": [],
           "token accuracy (teacher forced)": [], "x0 MSE (normalised)": []}
    for line in text.splitlines():
        m = VAE.match(line)
        if m:
            e = int(m.group(1))
            out["VAE reconstruction RMSE (rad)"].append((e, float(m.group(2))))
            out["VAE codes used"].append((e, float(m.group(3))))
            continue
        m = SEQ.match(line)
        if m:
            e = int(m.group(1))
            out["token cross-entropy"].append((e, float(m.group(2))))
            out["x0 MSE (normalised)"].append((e, float(m.group(3))))
            out["token accuracy (teacher forced)"].append((e, float(m.group(4))))
    return {k: v for k, v in out.items() if v}


def panel(name, points, w=360, h=200, pad=40, levels=()):
    """One SVG chart: the series as a polyline with its axis ranges written at the corners; levels,
    (label, y, colour) tuples, are dashed horizontal lines inside the range (a target, ground truth)."""
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    x0, x1 = min(xs), max(max(xs), min(xs) + 1)
    y0, y1 = min(ys + [y for _, y, _ in levels]), max(ys + [y for _, y, _ in levels])
    if y1 - y0 < 1e-12:
        y0, y1 = y0 - 0.5, y1 + 0.5
    sx = lambda x: pad + (x - x0) / (x1 - x0) * (w - 2 * pad)
    sy = lambda y: h - pad - (y - y0) / (y1 - y0) * (h - 2 * pad)
    line = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in points)
    dots = "".join(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="2.5"/>' for x, y in points)
    marks = "".join(f'<line x1="{pad}" x2="{w - pad}" y1="{sy(y):.1f}" y2="{sy(y):.1f}" stroke="{c}" stroke-dasharray="4 3"/>'
                    f'<text x="{w - pad - 2}" y="{sy(y) - 3:.1f}" text-anchor="end" fill="{c}">{html.escape(label)}</text>'
                    for label, y, c in levels)
    return (f'<svg width="{w}" height="{h}" xmlns="http://www.w3.org/2000/svg" font-family="sans-serif" font-size="11">'
            f'<text x="{w / 2}" y="16" text-anchor="middle" font-size="13">{html.escape(name)}</text>'
            f'<rect x="{pad}" y="{pad}" width="{w - 2 * pad}" height="{h - 2 * pad}" fill="none" stroke="#999"/>'
            f'{marks}<polyline points="{line}" fill="none" stroke="#1f77b4" stroke-width="2"/><g fill="#1f77b4">{dots}</g>'
            f'<text x="{pad - 4}" y="{pad + 4}" text-anchor="end">{y1:.4g}</text>'
            f'<text x="{pad - 4}" y="{h - pad}" text-anchor="end">{y0:.4g}</text>'
            f'<text x="{pad}" y="{h - pad + 14}">epoch {x0}</text>'
            f'<text x="{w - pad}" y="{h - pad + 14}" text-anchor="end">{x1}</text></svg>')


def write_html(series, path, title, levels=None, note=""):
    """series {name: points}; levels {name: [(label, y, colour)]} for the panels that have them."""
    body = "".join(panel(k, v, levels=(levels or {}).get(k, ())) for k, v in series.items())
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title></head>"
            f"<body><h2>{html.escape(title)}</h2>{note}<div style='display:flex;flex-wrap:wrap;gap:8px'>{body}</div>"
            "</body></html>\n")
    pathlib.Path(path).write_text(page)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", help="a tools/train_unihm.py log")
    p.add_argument("--out", required=True, help="the HTML page to write")
    a = p.parse_args(argv)
    try:
        text = pathlib.Path(a.log).read_text()
    except OSError as e:
        print(f"training_curves: {a.log}: {e.strerror}", file=sys.stderr)
        return 2
    series = parse_log(text)
    if not series:
        print(f"training_curves: {a.log}: no 'vae epoch' or 'epoch' lines (not a train_unihm.py log?)", file=sys.stderr)
        return 2
    write_html(series, a.out, pathlib.Path(a.log).stem)
    print(f"wrote {a.out} ({', '.join(f'{k}: {len(v)} epochs' for k, v in series.items())})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
