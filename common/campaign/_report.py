"""A campaign's report files: the raw rows, the statistics, the figures and one page.

What a campaign leaves behind has to be read without plumeforge: the per-trial rows as
CSV and JSON (pandas loads both), the analyses as JSON, one box-plot figure per
(comparison, metric) in the thesis's layout (J. Macedo: one panel per scenario, one box
per approach), and a report in Markdown and in one self-contained HTML page with the
thesis's p-value tables (normality, omnibus, pairwise with Bonferroni).

The report is built once as a list of blocks (headings, paragraphs, tables, figures,
lists) and rendered twice, so the Markdown and the HTML always say the same thing.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeAlias

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from common.campaign._results import GroupAnalysis

__all__ = ["rows_csv", "write_report"]

DASH = "—"
FIGURE_DPI = 150
NORMALITY_NAMES = {"ks": "Kolmogorov–Smirnov", "lilliefors": "Lilliefors",
                   "shapiro": "Shapiro–Wilk"}
OMNIBUS_NAMES = {"friedman": "Friedman", "rm_anova": "dependent ANOVA"}
CSS = """
body { font-family: system-ui, sans-serif; margin: 0; color: #222; background: #fff; }
main { max-width: 1100px; margin: 0 auto; padding: 1rem 1.5rem 3rem; }
h1 { font-size: 1.6rem; } h2 { margin-top: 2.5rem; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05rem; margin-top: 1.5rem; }
table { border-collapse: collapse; margin: 0.5rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; text-align: right; }
th { background: #f2f2f2; } td:first-child, th:first-child { text-align: left; }
caption { caption-side: top; text-align: left; font-weight: 600; padding: 0.3rem 0;
          white-space: nowrap; }
strong { color: #a40000; }
figure { margin: 1rem 0; } figure svg { max-width: 100%; height: auto; }
figcaption { font-size: 0.85rem; color: #555; }
p.note { font-size: 0.85rem; color: #444; }
"""


# ---------------------------------------------------------------- the report's blocks


@dataclass(frozen=True)
class Cell:
    """One table cell: `value`, emphasised when `marked` (significant), then `suffix`."""

    value: str
    marked: bool = False
    suffix: str = ""


@dataclass(frozen=True)
class Heading:
    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    text: str
    note: bool = False  # a remark under a table (smaller in HTML)


@dataclass(frozen=True)
class Table:
    caption: str
    header: list[str]
    rows: list[list[Cell]]


@dataclass(frozen=True)
class FigureBlock:
    png: str  # relative to the report
    svg: Path
    caption: str


@dataclass(frozen=True)
class Bullets:
    items: list[str] = field(default_factory=list)


Block: TypeAlias = Heading | Paragraph | Table | FigureBlock | Bullets


# ---------------------------------------------------------------- public entry point


def write_report(out_dir: Path, *, title: str, rows: Sequence[Mapping[str, Any]],
                 analyses: Sequence[GroupAnalysis], metrics: Mapping[str, str],
                 description: str = "") -> dict[str, Path]:
    """Write the campaign's rows, statistics, figures and report into `out_dir`.

    `metrics` maps a metric key to its label with unit, in display order. Returns what
    was written, by name relative to `out_dir` ("results.csv", "figures/x_y.png", ...).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {"results.csv": _write_csv(out_dir / "results.csv", rows),
               "results.json": _write_json(out_dir / "results.json", [dict(r) for r in rows]),
               "stats.json": _write_json(out_dir / "stats.json",
                                         [a.to_dict() for a in analyses])}
    sections = _sections(analyses, metrics)
    figures: dict[Section, FigureBlock] = {}
    for key, group in sections.items():
        comparison, _, metric = key
        fig = draw_figure(rows, group, label=_label(metrics, metric))
        stem = f"figures/{_safe(_section_name(key, sections)).strip('_')}_{_safe(metric)}"
        for ext in ("png", "svg"):
            written[f"{stem}.{ext}"] = _save_figure(fig, out_dir / f"{stem}.{ext}")
        figures[key] = FigureBlock(
            f"{stem}.png", out_dir / f"{stem}.svg",
            f"{_label(metrics, metric)} by {_section_name(key, sections)}: one box per "
            f"{comparison}, the per-trial values")
    for stale in sorted((out_dir / "figures").glob("*")):  # an earlier report's figures
        if stale.suffix in (".png", ".svg") and f"figures/{stale.name}" not in written:
            stale.unlink()
    blocks = _report_blocks(title, description, sections, metrics, figures)
    written["report.md"] = _write_text(out_dir / "report.md", render_markdown(blocks))
    written["report.html"] = _write_text(out_dir / "report.html", render_html(title, blocks))
    return written


# ---------------------------------------------------------------- raw data and statistics


def _columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Every key of every row, in the order first seen (rows need not share their keys)."""
    seen: dict[str, None] = {}
    for row in rows:
        seen.update(dict.fromkeys(row))
    return list(seen)


def rows_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV; a missing key or None is an empty field (pandas reads it as NaN)."""
    out = io.StringIO(newline="")
    writer = csv.DictWriter(out, fieldnames=_columns(rows), restval="")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return out.getvalue()


def _write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    path.write_text(rows_csv(rows), encoding="utf-8", newline="")
    return path


def _plain(value: Any) -> Any:
    """`value` as strict JSON can hold it: NaN and infinities become None (null), tuples
    lists, numpy scalars Python ones (a browser's JSON.parse rejects a bare NaN)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _write_json(path: Path, data: Any) -> Path:
    path.write_text(json.dumps(_plain(data), indent=2, allow_nan=False) + "\n",
                    encoding="utf-8")
    return path


def _write_text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _safe(name: str) -> str:
    """A file-name-safe version of a factor or metric key."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _label(metrics: Mapping[str, str], metric: str) -> str:
    return metrics.get(metric, metric)


Section = tuple[str, tuple[str, ...], str]  # (compared factor, its levels, metric)


def _sections(analyses: Sequence[GroupAnalysis],
              metrics: Mapping[str, str]) -> dict[Section, list[GroupAnalysis]]:
    """The analyses by (comparison, compared levels, metric): comparisons as first seen,
    metrics in the display order of `metrics` (then any other metric, as first seen)."""
    order = {m: i for i, m in enumerate(metrics)}
    compared = list(dict.fromkeys((a.comparison, tuple(a.levels)) for a in analyses))
    by_key: dict[Section, list[GroupAnalysis]] = {}
    for a in analyses:
        by_key.setdefault((a.comparison, tuple(a.levels), a.metric), []).append(a)
    return dict(sorted(by_key.items(), key=lambda kv: (
        compared.index(kv[0][:2]), order.get(kv[0][2], len(order)))))


def _section_name(key: Section, sections: Iterable[Section]) -> str:
    """The compared factor, with its levels when another section compares other levels
    of the same factor (the thesis's separate tables over one campaign)."""
    comparison, levels, _ = key
    if len({k[1] for k in sections if k[0] == comparison}) == 1:
        return comparison
    return f"{comparison} ({', '.join(levels)})"


def group_label(group: Mapping[str, str]) -> str:
    """A group's fixed factors' values, e.g. "stable, corner" (the thesis's panel titles)."""
    return ", ".join(group.values()) or "all"


def _levels(analyses: Sequence[GroupAnalysis]) -> list[str]:
    """The compared factor's levels over all groups, in the campaign's order."""
    return list(dict.fromkeys(level for a in analyses for level in a.levels))


# ---------------------------------------------------------------- figures


def trial_values(rows: Iterable[Mapping[str, Any]], comparison: str, level: str,
                 group: Mapping[str, str], metric: str) -> list[float]:
    """The per-trial values of `metric` for one level in one group, missing ones skipped."""
    values = []
    for row in rows:
        if str(row.get(comparison)) != level:
            continue
        if any(str(row.get(k)) != v for k, v in group.items()):
            continue
        value = row.get(metric)
        if value is not None and math.isfinite(float(value)):
            values.append(float(value))
    return values


def panel_grid(groups: Sequence[Mapping[str, str]]) -> list[list[int]]:
    """Where each group's panel goes, as rows of indices into `groups`.

    Groups forming a full grid over two fixed factors are laid out as the thesis does:
    one row per value of the second factor, one column per value of the first. Any other
    set of groups is one row, in order.
    """
    keys = list(groups[0]) if groups else []
    cells = [tuple(g.get(k) for k in keys) for g in groups]
    if len(keys) == 2 and all(list(g) == keys for g in groups):
        firsts = list(dict.fromkeys(c[0] for c in cells))
        seconds = list(dict.fromkeys(c[1] for c in cells))
        if len(set(cells)) == len(cells) == len(firsts) * len(seconds):
            return [[cells.index((f, s)) for f in firsts] for s in seconds]
    return [list(range(len(groups)))]


def _is_rate(metric: str) -> bool:
    """Success rates are drawn on a fixed 0..1 axis, so figures compare at a glance."""
    return metric.endswith("_rate")


def draw_figure(rows: Sequence[Mapping[str, Any]], analyses: Sequence[GroupAnalysis], *,
                label: str) -> Figure:
    """One (comparison, metric)'s figure: a panel per group, a box per level, shared y."""
    comparison, metric = analyses[0].comparison, analyses[0].metric
    levels = _levels(analyses)
    grid = panel_grid([a.group for a in analyses])
    nrows, ncols = len(grid), len(grid[0])
    fig = Figure(figsize=(1.6 + 0.75 * len(levels) * ncols, 0.6 + 2.9 * nrows),
                 layout="constrained")
    FigureCanvasAgg(fig)  # the Agg canvas: no pyplot, no global state
    axes = fig.subplots(nrows, ncols, sharey=True, squeeze=False)
    for r, grid_row in enumerate(grid):
        for c, index in enumerate(grid_row):
            ax: Axes = axes[r][c]
            group = analyses[index].group
            samples = [trial_values(rows, comparison, lv, group, metric) for lv in levels]
            _draw_panel(ax, levels, samples, group_label(group))
            if c == 0:
                ax.set_ylabel(label)
            if r == nrows - 1:
                ax.set_xlabel(comparison)
    if _is_rate(metric):
        axes[0][0].set_ylim(-0.03, 1.03)
    fig.suptitle(f"{label} by {comparison}")
    return fig


def _draw_panel(ax: Axes, levels: Sequence[str], samples: Sequence[list[float]],
                title: str) -> None:
    """The boxes of one group, each with its median written on it (levels without any
    value keep their place on the axis, empty)."""
    positions = [i + 1 for i, s in enumerate(samples) if s]
    if positions:
        ax.boxplot([s for s in samples if s], positions=positions, widths=0.6,
                   medianprops={"color": "tab:red"})
    for x in positions:
        median = _median(samples[x - 1])
        ax.text(x, median, f"{median:.3g}", ha="center", va="bottom", fontsize=7,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                      "alpha": 0.75})
    ax.set_xticks(range(1, len(levels) + 1), list(levels))
    ax.set_xlim(0.4, len(levels) + 0.6)
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)


def _median(values: Sequence[float]) -> float:
    ordered = sorted(values)
    mid = len(ordered) // 2
    return ordered[mid] if len(ordered) % 2 else (ordered[mid - 1] + ordered[mid]) / 2


def _save_figure(fig: Figure, path: Path) -> Path:
    """PNG at 150 dpi; SVG without a date, so writing the same figure twice gives the same
    picture."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".svg":
        fig.savefig(path, format="svg", metadata={"Date": None})
    else:
        fig.savefig(path, format="png", dpi=FIGURE_DPI)
    return path


# ---------------------------------------------------------------- tables


def _p(value: float | None) -> str:
    """A p-value to 3 significant digits, as the thesis writes them: 3.81e-03."""
    if value is None or not math.isfinite(value):
        return DASH
    return f"{value:.2e}"


def _num(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return DASH
    return f"{value:.3g}"


def _a12(value: float) -> str:
    """A12 lies in 0..1: two decimals, as effect sizes are usually read."""
    return f"{value:.2f}" if math.isfinite(value) else DASH


def _is_significant(p: float | None, alpha: float) -> bool:
    return p is not None and math.isfinite(p) and p < alpha


def summary_table(analyses: Sequence[GroupAnalysis], label: str) -> Table:
    """Per group: each level's median with its bootstrap CI, and the paired n."""
    levels = _levels(analyses)
    body = [[Cell(group_label(a.group)), *(_median_cell(a, lv) for lv in levels),
             Cell(str(a.n))] for a in analyses]
    return Table(f"{label}: median [bootstrap 95% CI] by {analyses[0].comparison}",
                 ["group", *levels, "n"], body)


def _median_cell(a: GroupAnalysis, level: str) -> Cell:
    if level not in a.medians:
        return Cell(DASH)
    lo, hi = a.median_ci.get(level, (math.nan, math.nan))
    return Cell(f"{_num(a.medians[level])} [{_num(lo)}, {_num(hi)}]")


def normality_table(analyses: Sequence[GroupAnalysis]) -> Table:
    """Rows = levels, columns = groups; a p-value below alpha (not normal) is marked."""
    tests = " / ".join(dict.fromkeys(NORMALITY_NAMES.get(a.normality_test, a.normality_test)
                                     for a in analyses))
    body = [[Cell(level), *(_p_cell(a.normality_p.get(level), a.alpha) for a in analyses)]
            for level in _levels(analyses)]
    return Table(f"Normality ({tests}): p-values, marked when < {analyses[0].alpha:g}",
                 ["level", *(group_label(a.group) for a in analyses)], body)


def omnibus_table(analyses: Sequence[GroupAnalysis]) -> Table:
    """One row: the omnibus test and its p-value per group ("—" with two levels)."""
    cells = [_omnibus_cell(a) for a in analyses]
    return Table(f"Omnibus test: p-values, marked when < {analyses[0].alpha:g}",
                 ["test", *(group_label(a.group) for a in analyses)],
                 [[Cell("omnibus"), *cells]])


def _omnibus_cell(a: GroupAnalysis) -> Cell:
    if a.omnibus_test is None:
        return Cell(DASH)
    name = OMNIBUS_NAMES.get(a.omnibus_test, a.omnibus_test)
    p = _p(a.omnibus_p)
    return Cell(p, _is_significant(a.omnibus_p, a.alpha), f" ({name})")


def _p_cell(p: float | None, alpha: float) -> Cell:
    return Cell(_p(p), _is_significant(p, alpha))


def pairwise_table(analyses: Sequence[GroupAnalysis]) -> Table:
    """Rows = pairs "a vs b", columns = groups; cells are "p (A12)", marked when significant
    after Bonferroni, "—" where no pairwise test was run."""
    pairs = list(dict.fromkeys((r.a, r.b) for a in analyses for r in a.pairwise))
    if not pairs:  # no group's omnibus was significant: still show which pairs there are
        levels = _levels(analyses)
        pairs = [(x, y) for i, x in enumerate(levels) for y in levels[i + 1:]]
    body = [[Cell(f"{x} vs {y}"), *(_pair_cell(a, x, y) for a in analyses)] for x, y in pairs]
    return Table("Pairwise tests: p (A12), marked when significant after Bonferroni",
                 ["pair", *(group_label(a.group) for a in analyses)], body)


def _pair_cell(a: GroupAnalysis, x: str, y: str) -> Cell:
    for r in a.pairwise:
        if (r.a, r.b) == (x, y):
            return Cell(_p(r.p), bool(r.significant), f" ({_a12(r.a12)})")
    return Cell(DASH)


def bonferroni_sentences(analyses: Sequence[GroupAnalysis]) -> list[str]:
    """The thesis's remark under a pairwise table, once per distinct (alpha, pairs)."""
    sentences = []
    for a in analyses:
        pairs = round(a.alpha / a.alpha_adjusted) if a.alpha_adjusted > 0 else 0
        sentences.append(f"Bonferroni: significance at {a.alpha:g} / {pairs} = "
                         f"{_p(a.alpha_adjusted)}")
    return list(dict.fromkeys(sentences))


def _notes(analyses: Sequence[GroupAnalysis]) -> list[str]:
    """The analyses' notes and their pairwise tests' notes, each with its group."""
    notes = []
    for a in analyses:
        where = group_label(a.group)
        notes += [f"{where}: {n}" for n in a.notes]
        notes += [f"{where}, {r.a} vs {r.b}: {r.note}" for r in a.pairwise if r.note]
    return notes


def _report_blocks(title: str, description: str,
                   sections: Mapping[Section, list[GroupAnalysis]],
                   metrics: Mapping[str, str],
                   figures: Mapping[Section, FigureBlock]) -> list[Block]:
    """The report's content, in order: title, description, summaries, then per section
    its figure and tables."""
    blocks: list[Block] = [Heading(1, title)]
    blocks += [Paragraph(p.strip()) for p in re.split(r"\n\s*\n", description) if p.strip()]
    blocks.append(Heading(2, "Summary"))
    for (_, _, metric), group in sections.items():
        blocks.append(summary_table(group, _label(metrics, metric)))
    for key, group in sections.items():
        blocks.append(Heading(2, f"{_label(metrics, key[2])} by {_section_name(key, sections)}"))
        blocks += [figures[key], normality_table(group), omnibus_table(group),
                   pairwise_table(group)]
        blocks += [Paragraph(s, note=True) for s in bonferroni_sentences(group)]
        notes = _notes(group)
        if notes:
            blocks += [Paragraph("Notes:"), Bullets(notes)]
    return blocks


# ---------------------------------------------------------------- Markdown


def render_markdown(blocks: Sequence[Block]) -> str:
    """The report as Markdown; figures are links to their PNG files."""
    return "\n\n".join(_markdown(b) for b in blocks) + "\n"


def _markdown(block: Block) -> str:
    if isinstance(block, Heading):
        return f"{'#' * block.level} {block.text}"
    if isinstance(block, Paragraph):
        return f"_{block.text}_" if block.note else block.text
    if isinstance(block, Table):
        return _markdown_table(block)
    if isinstance(block, FigureBlock):
        return f"![{block.caption}]({block.png})"
    return "\n".join(f"- {item}" for item in block.items)


def _markdown_table(table: Table) -> str:
    lines = [f"**{table.caption}**", "", _md_row(table.header),
             _md_row(["---", *("---:" for _ in table.header[1:])])]
    lines += [_md_row([_md_cell(c) for c in row]) for row in table.rows]
    return "\n".join(lines)


def _md_row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _md_cell(cell: Cell) -> str:
    return (f"**{cell.value}**" if cell.marked else cell.value) + cell.suffix


# ---------------------------------------------------------------- HTML


def render_html(title: str, blocks: Sequence[Block]) -> str:
    """The report as one page that needs nothing else: inline CSS, figures as inline SVG."""
    body = "\n".join(_html(b, i) for i, b in enumerate(blocks))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{html.escape(title)}</title>\n<link rel=\"icon\" href=\"data:,\">\n"
            f"<style>{CSS}</style>\n</head>\n<body>\n<main>\n{body}\n</main>\n</body>\n"
            "</html>\n")


def _html(block: Block, index: int) -> str:
    if isinstance(block, Heading):
        return f"<h{block.level}>{html.escape(block.text)}</h{block.level}>"
    if isinstance(block, Paragraph):
        css = ' class="note"' if block.note else ""
        return f"<p{css}>{html.escape(block.text)}</p>"
    if isinstance(block, Table):
        return _html_table(block)
    if isinstance(block, FigureBlock):
        svg = inline_svg(block.svg.read_text(encoding="utf-8"), f"f{index}-", block.caption)
        return f"<figure>\n{svg}\n<figcaption>{html.escape(block.caption)}</figcaption>\n</figure>"
    items = "".join(f"<li>{html.escape(item)}</li>" for item in block.items)
    return f"<ul>{items}</ul>"


def _html_table(table: Table) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(_html_cell(c, first=(i == 0)) for i, c in enumerate(row))
                   + "</tr>\n" for row in table.rows)
    return (f"<table>\n<caption>{html.escape(table.caption)}</caption>\n"
            f"<thead><tr>{head}</tr></thead>\n<tbody>\n{body}</tbody>\n</table>")


def _html_cell(cell: Cell, *, first: bool) -> str:
    value = html.escape(cell.value)
    if cell.marked:
        value = f"<strong>{value}</strong>"
    tag = "th" if first else "td"
    return f"<{tag}>{value}{html.escape(cell.suffix)}</{tag}>"


def inline_svg(svg: str, prefix: str, label: str) -> str:
    """Matplotlib's SVG file as an element of an HTML page.

    The XML prolog, the DOCTYPE (which names a URL) and the metadata go; every id and
    every reference to one gets `prefix`, since several figures on one page would
    otherwise share ids such as "axes_1" or a glyph's "DejaVuSans-30".
    """
    svg = svg[svg.index("<svg"):]
    svg = re.sub(r"<metadata>.*?</metadata>\s*", "", svg, flags=re.S)
    svg = re.sub(r'\bid="([^"]+)"', rf'id="{prefix}\1"', svg)
    svg = re.sub(r'href="#([^"]+)"', rf'href="#{prefix}\1"', svg)
    svg = re.sub(r"url\(#([^)]+)\)", rf"url(#{prefix}\1)", svg)
    return svg.replace("<svg ", f'<svg role="img" aria-label="{html.escape(label)}" ', 1)
