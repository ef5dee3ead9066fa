"""A report page written twice as it is built: self-contained HTML and a Markdown twin that links figure files.

Every piece of text goes through :func:`html.escape` on the HTML side and :func:`md_escape` in tables on the
Markdown side; figures are saved as SVG + PNG and embedded in the HTML as base64 palette PNG.
"""

from __future__ import annotations

import base64
import html
import io
import re
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure
from PIL import Image

from deniednav.analysis.style import save_figure

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 1200px; margin: 2em auto;
       padding: 0 1em; color: #222; line-height: 1.45; }
h1, h2, h3 { line-height: 1.2; }
.table { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0; }
figure img { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
details { margin: 0.4em 0; }
"""

NUMERIC = re.compile(r"^[-+]?[\d.]+(e[-+]?\d+)?( ± [\d.]+(e[-+]?\d+)?)?$")


@dataclass(frozen=True)
class Table:
    """A table of already formatted cells."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


def md_escape(text: str) -> str:
    """A table cell for Markdown: no pipes or newlines that would break the row."""
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def md_inline(text: str) -> str:
    """Text for a Markdown line or an image's alt text: brackets (which would end the alt text) dropped;
    backslashes, asterisks, underscores and backticks (which start emphasis or code) escaped, so that
    ``goal_noise`` shows as written."""
    return re.sub(r"([\\*_`])", r"\\\1", re.sub(r"[\[\]]", "", text))


def figure_name(text: str) -> str:
    """A file-name-safe figure name: letters, digits, ``.``, ``_`` and ``-`` only."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._") or "figure"


@dataclass
class Page:
    """The page under construction. ``figures_dir`` receives the figure files; Markdown links them through
    ``md_prefix`` (the folder as seen from the Markdown file)."""

    figures_dir: Path
    md_prefix: str
    html_parts: list[str] = field(default_factory=list)
    md_parts: list[str] = field(default_factory=list)
    written: list[Path] = field(default_factory=list)
    """Every figure file written, in order."""

    def heading(self, level: int, text: str) -> None:
        anchor = figure_name(text.lower())
        self.html_parts.append(f'<h{level} id="{anchor}">{html.escape(text)}</h{level}>')
        self.md_parts.append(f"{'#' * level} {text}")

    def text(self, text: str) -> None:
        self.html_parts.append(f"<p>{html.escape(text)}</p>")
        self.md_parts.append(text)

    def table(self, table: Table) -> None:
        head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
        body = "".join(
            "<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in table.rows
        )  # one row per line would bloat big tables for no reader
        self.html_parts.append(  # a wide table scrolls in its own box instead of running off the page
            f'<div class="table"><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'
        )
        lines = ["| " + " | ".join(md_escape(h) for h in table.header) + " |", "|" + "---|" * len(table.header)]
        lines += ["| " + " | ".join(md_escape(c) for c in row) + " |" for row in table.rows]
        self.md_parts.append("\n".join(lines))

    def figure(self, name: str, fig: Figure, caption: str) -> str:
        """Save ``fig`` as ``<name>.svg`` and ``<name>.png`` (name made unique and file-safe) and show it.

        Returns the name used.
        """
        name = self._unique(figure_name(name))
        svg, png = save_figure(fig, self.figures_dir / name)
        self.written += [svg, png]
        data = base64.b64encode(_compact_png(png)).decode("ascii")
        self.html_parts.append(
            f'<figure><img data-figure="{html.escape(name)}" alt="{html.escape(png.name)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(caption)}</figcaption></figure>'
        )
        alt = md_inline(caption)
        self.md_parts.append(f"![{alt}]({self.md_prefix}/{png.name})\n\n{alt} ([SVG]({self.md_prefix}/{svg.name}))")
        return name

    def details(self, summary: str, blocks: list[tuple[str, str]]) -> None:
        """A collapsed block holding ``(label, YAML text)`` pairs as code."""
        inner = "".join(f"<p>{html.escape(label)}</p><pre>{html.escape(code)}</pre>" for label, code in blocks)
        self.html_parts.append(f"<details><summary>{html.escape(summary)}</summary>{inner}</details>")
        md = [f"<details><summary>{html.escape(summary)}</summary>", ""]
        for label, code in blocks:
            md += [label, "", "```yaml", code.rstrip("\n"), "```", ""]
        self.md_parts.append("\n".join([*md, "</details>"]))

    def render_html(self, title: str) -> str:
        body = "\n".join(self.html_parts)
        return (
            f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{html.escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            f"<h1>{html.escape(title)}</h1>\n{body}\n</body>\n</html>\n"
        )

    def render_markdown(self, title: str) -> str:
        return f"# {title}\n\n" + "\n\n".join(self.md_parts) + "\n"

    def _unique(self, name: str) -> str:
        taken = {p.name.rsplit(".", 1)[0] for p in self.written}
        candidate, n = name, 2
        while candidate in taken:
            candidate, n = f"{name}-{n}", n + 1
        return candidate


def _compact_png(png: Path) -> bytes:
    """The PNG reduced to a 256-colour palette for embedding: about a third of the bytes for these figures,
    so a report of many path plots stays loadable. The files beside the report keep every colour."""
    with Image.open(png) as image:
        small = image.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    buffer = io.BytesIO()
    small.save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def _cell(text: str) -> str:
    kind = ' class="num"' if NUMERIC.match(text) else ""
    return f"<td{kind}>{html.escape(text)}</td>"
