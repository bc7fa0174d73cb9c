"""Output of the benchmarks: markdown tables, a JSON file and the work-precision plot.

A table is a list of row dicts and a list of columns (header, key, format); the same rows go to
the JSON file unformatted, so the markdown is only a view of the data.
"""
from __future__ import annotations

import json
import math
from pathlib import Path


def fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, str) or not spec:
        return str(value)
    return format(value, spec)


def table(rows: list[dict], columns: list[tuple[str, str, str]]) -> str:
    """Markdown table; columns are (header, row key, format spec)."""
    head = "| " + " | ".join(c[0] for c in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(fmt(r.get(key), spec) for _, key, spec in columns) + " |"
            for r in rows]
    return "\n".join([head, rule, *body])


def write(out_dir: Path, name: str, markdown: str, data: dict) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    md, js = out_dir / f"{name}.md", out_dir / f"{name}.json"
    md.write_text(markdown.rstrip() + "\n")
    js.write_text(json.dumps(data, indent=1, default=_json_default) + "\n")
    return [md, js]


def _json_default(obj):
    if hasattr(obj, "tolist"):        # numpy arrays and scalars
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def pareto_plot(path: Path, panels: list[dict], title: str) -> Path:
    """Log-log error against wall seconds per simulated second, one panel per error measure,
    saved as `path` (see pareto_figure)."""
    import matplotlib.pyplot as plt
    fig = pareto_figure(panels, title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def pareto_figure(panels: list[dict], title: str):
    """The work-precision figure.

    panels: [{"title", "ylabel", "series": {(family, variant): [(cost, error, point_label)]},
    optionally "alt_series" (same form, drawn dashed with open markers, e.g. a corrected error)
    and "references" [(error, label)]: published errors of another method at unknown cost,
    drawn as labelled dotted lines}].
    A family (solver/kernel) keeps one colour, a variant (time-step policy) one marker; the
    points of a series (one setting at several resolutions) are joined by a line. The legend
    holds every series drawn in any panel. Point labels (dx) never overlap: each tries a few
    places around its point, and is left out where all are taken (points of several series
    on top of each other then share one label).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    keys = sorted({k for p in panels for k in p["series"]})
    families = sorted({f for f, _ in keys})
    variants = sorted({v for _, v in keys})
    colours = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
    markers = {v: "osD^vP*X"[i % 8] for i, v in enumerate(variants)}
    fig, axes = plt.subplots(1, len(panels), figsize=(5.4 * len(panels), 4.6), squeeze=False)
    legend, labels = {}, []   # labels: (axes, x, y, text) to place once the layout is fixed
    for ax, panel in zip(axes[0], panels):
        for series, alt in ((panel["series"], False), (panel.get("alt_series", {}), True)):
            for key in keys:
                pts = sorted((c, e, s) for c, e, s in series.get(key, [])
                             if c and e and math.isfinite(c) and math.isfinite(e)
                             and c > 0 and e > 0)
                if not pts:
                    continue
                xs, ys, _ = zip(*pts)
                (line,) = ax.plot(xs, ys, marker=markers[key[1]], color=colours[key[0]],
                                  alpha=0.85, linestyle="--" if alt else "-",
                                  markerfacecolor="none" if alt else None)
                if not alt:
                    legend.setdefault(f"{key[0]}, {key[1]}", line)
                labels += [(ax, x, y, s) for x, y, s in pts]
        for value, text in panel.get("references", []):
            ax.axhline(value, color="0.35", linestyle=":", linewidth=1.0)
            ax.annotate(text, (1.0, value), xycoords=("axes fraction", "data"),
                        xytext=(-3, 2), textcoords="offset points", ha="right", fontsize=6,
                        color="0.35")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        lo, hi = ax.get_ylim()
        if hi < 10.0 * lo:        # within a decade: no major tick may fall inside, label minors
            ax.yaxis.set_minor_formatter(FormatStrFormatter("%.2g"))
        ax.set_xlabel("wall seconds per simulated second")
        ax.set_ylabel(panel["ylabel"])
        ax.set_title(panel["title"], fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    names = sorted(legend)
    fig.legend([legend[n] for n in names], names, loc="lower center",
               ncol=min(4, max(len(names), 1)), fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.03 + 0.035 * math.ceil(len(names) / 4), 1, 1))
    _place_labels(fig, labels)
    return fig


LABEL_OFFSETS = ((4, 3), (4, -9), (-14, 3), (-14, -9))   # points from the marker


def _place_labels(fig, labels) -> None:
    """Annotate each point at the first offset where its text overlaps no earlier label."""
    renderer = fig.canvas.get_renderer()
    placed = {}
    for ax, x, y, text in labels:
        taken = placed.setdefault(ax, [])
        for offset in LABEL_OFFSETS:
            t = ax.annotate(text, (x, y), textcoords="offset points", xytext=offset,
                            fontsize=6, color="0.25")
            box = t.get_window_extent(renderer)
            if not any(box.overlaps(b) for b in taken):
                taken.append(box)
                break
            t.remove()
