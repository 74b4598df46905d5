r"""What every study and report writes with: figures, PNG, CSV, HTML, and where a run's files go.

**Figures** are matplotlib :class:`~matplotlib.figure.Figure` objects on the Agg canvas,
through the object-oriented API (no pyplot, no global backend switch, no screen):
:func:`figure` makes one, :func:`rendered` / :func:`png` render it, :func:`write_png` writes it
atomically.

**CSV** files have one header row, then one row per record; a float is written by a
:data:`FloatFormat`, by default :func:`number` (``repr``: the shortest text that parses back to
the same float64), strings as they are. :func:`columns_text` writes columns, :func:`rows_text`
rows (after optional ``#`` comment lines); :func:`read_columns` / :func:`read_columns_text`
give them back as arrays, :func:`read_rows` as dicts of text.

**HTML**: the report pages' one stylesheet (:data:`CSS`), the image-check script
(:data:`SCRIPT`), the page model (:class:`Section` of :class:`FigureEntry`) and its fragments.

**Run folder layout**: where a run's report, a sweep's table and page, and a run's bounce rows
go (:func:`report_dir`, :func:`bounce_csv`, :data:`SWEEP_TABLE`, ...).
"""

from __future__ import annotations

import csv
import html
import io
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

# ------------------------------------------------------------------------------ figures
#: Resolution of the report's and the impedance studies' figures [dots per inch].
DPI = 110


def figure(width: float, height: float, *, dpi: float = DPI, layout: str | None = None):
    """A matplotlib Figure of ``width`` x ``height`` inches at ``dpi`` on its own Agg canvas;
    ``layout`` as matplotlib's (``"constrained"``, ``"tight"`` or None)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def rendered(fig) -> tuple[bytes, tuple[int, int]]:
    """The PNG bytes of ``fig`` and its size in pixels (width, height)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    w, h = fig.canvas.get_width_height()
    return buf.getvalue(), (int(w), int(h))


def png(fig) -> bytes:
    """The PNG bytes of ``fig``."""
    return rendered(fig)[0]


def write_png(fig, path: str | Path) -> Path:
    """Render ``fig`` to PNG and write it atomically at ``path``."""
    write_bytes_atomic(path, png(fig))
    return Path(path)


# ------------------------------------------------------------------------------ CSV
#: How a float becomes CSV text.
FloatFormat = Callable[[float], str]


def number(x: float) -> str:
    """``repr`` of the float: the shortest text that parses back to the same float64."""
    return repr(float(x))


def cell(value, fmt: FloatFormat = number) -> str:
    """One CSV cell: a float (Python or numpy) by ``fmt``, a string as it is, None empty (as
    the csv module writes it), anything else by ``str``."""
    if isinstance(value, str):
        return value
    if value is None:
        return ""
    if isinstance(value, (float, np.floating)):
        return fmt(value)
    return str(value)


def comment_lines(text: str) -> str:
    """``text`` as ``#`` comment lines (blank lines dropped)."""
    return "".join(f"# {line}\n" for line in str(text).splitlines() if line.strip())


def rows_text(header: Sequence[str], rows: Iterable[Sequence], comments: Sequence[str] = (),
              fmt: FloatFormat = number) -> str:
    """CSV text: the ``comments`` as ``#`` lines, one header row, then ``rows`` (cells by
    :func:`cell`; quoted where a cell holds a comma or a quote)."""
    out = io.StringIO()
    for text in comments:
        out.write(comment_lines(text))
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    w.writerows([cell(v, fmt) for v in row] for row in rows)
    return out.getvalue()


def columns_text(header: Sequence[str], columns: Sequence[Sequence],
                 fmt: FloatFormat = number) -> str:
    """CSV text of equally long ``columns`` (arrays or lists), one row per index; a float
    array's values by ``fmt``, other cells by :func:`cell`."""
    cols = []
    for c in columns:
        if isinstance(c, np.ndarray) and c.dtype.kind == "f":
            cols.append([fmt(v) for v in c.tolist()])
        else:
            cols.append([v if isinstance(v, str) else
                         (fmt(v) if isinstance(v, float) else str(v)) for v in c])
    return rows_text(header, zip(*cols))


def read_columns_text(text: str) -> dict[str, NDArray]:
    """CSV text back as columns: a float array where every cell parses as a number (an empty
    cell is nan), a string array otherwise; ``#`` and empty lines are skipped.

    Raises:
        ValueError: no header.
    """
    rows = list(csv.reader(line for line in text.splitlines()
                           if line and not line.startswith("#")))
    if not rows:
        raise ValueError("empty CSV")
    header, body = rows[0], rows[1:]
    out: dict[str, NDArray] = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in values],
                                 dtype=float)
        except ValueError:
            out[name] = np.array(values)
    return out


def read_columns(path: str | Path) -> dict[str, NDArray]:
    """:func:`read_columns_text` of the file at ``path``."""
    return read_columns_text(Path(path).read_text(encoding="utf-8"))


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a CSV file as header -> text dicts.

    Raises:
        OSError, UnicodeDecodeError, csv.Error: unreadable.
    """
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def study_rows(path: Path, what: str, lacks: str, command: str,
               columns: Sequence[str] = ()) -> list[dict[str, str]]:
    """The rows a study wrote for a run's report (``path``), or none when it has not run.

    ``what`` names them in an error ("the stability study's results"), ``lacks`` is the verb
    phrase for missing columns ("the stability study's results lack"), ``command`` the verb
    that writes them again; ``columns``: those the report reads.

    Raises:
        ReportError: The file exists but cannot be read as CSV, or lacks one of ``columns``.
    """
    from .errors import ReportError

    if not path.is_file():
        return []
    try:
        rows = read_rows(path)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReportError(f"{path}: cannot read {what}: {exc}") from None
    missing = [k for k in columns if rows and k not in rows[0]]
    if missing:
        raise ReportError(f"{path}: {lacks} {', '.join(missing)}: run {command} again")
    return rows


# ------------------------------------------------------------------------------ HTML
@dataclass
class FigureEntry:
    """One figure of a page: ``key`` names its PNG; ``csvs`` maps each CSV's file stem to its
    text; caption in plain text; ``size`` in pixels (width, height)."""

    key: str
    title: str
    caption: str
    png: bytes
    size: tuple[int, int]
    csvs: dict[str, str]


@dataclass
class Section:
    """One section of a page: a heading, an introduction, figures and HTML tables."""

    key: str
    title: str
    intro: str = ""
    figures: list[FigureEntry] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)  # HTML fragments, already escaped


CSS = """
body { font-family: "DejaVu Sans", Arial, sans-serif; margin: 1.5em auto; max-width: 1150px;
       color: #222; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.2em; margin-top: 1.8em;
     border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
table.summary th { background: #f3f3f3; white-space: nowrap; }
table.grid thead th { background: #f3f3f3; }
caption { text-align: left; font-weight: bold; padding: 0.2em 0; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; height: auto;
         border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; max-width: 60em; }
.absent { color: #555; } nav a { margin-right: 0.8em; }
"""

#: Marks each ``<img>`` ``data-loaded="yes"``/``"no"`` (``naturalWidth > 0``) and ``<body
#: data-images-loaded="k/n">`` once the page has loaded: a headless browser's dumped DOM then
#: tells whether every figure loaded.
SCRIPT = """<script>
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) {
    var good = imgs[i].complete && imgs[i].naturalWidth > 0;
    imgs[i].setAttribute("data-loaded", good ? "yes" : "no"); if (good) { ok++; }
  }
  document.body.setAttribute("data-images-loaded", ok + "/" + imgs.length);
});
</script>"""


def page_start(title: str) -> list[str]:
    """The first parts of a page: the head (inline CSS, no external resource) and its
    ``<h1>``."""
    return [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>",
            f"<h1>{html.escape(title)}</h1>"]


def kv_table(rows: Sequence[tuple[str, str]], cls: str = "summary") -> str:
    """A two-column table of (what, value) pairs."""
    body = "".join(f"<tr><th scope=\"row\">{html.escape(k)}</th><td>{html.escape(v)}</td></tr>"
                   for k, v in rows)
    return f"<table class=\"{cls}\">{body}</table>"


def grid_table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str) -> str:
    """A table with a caption, a header row and one row per record."""
    head = "".join(f"<th scope=\"col\">{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                   for r in rows)
    return (f"<table class=\"grid\"><caption>{html.escape(caption)}</caption>"
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def section_html(s: Section) -> str:
    """One section: heading, introduction, tables, figures (PNG by relative path, caption,
    links to its CSVs)."""
    parts = [f"<section id=\"{s.key}\"><h2>{html.escape(s.title)}</h2>"]
    if s.intro:
        parts.append(f"<p>{html.escape(s.intro)}</p>")
    parts += s.tables
    for f in s.figures:
        links = ", ".join(f"<a href=\"{html.escape(c)}.csv\">{html.escape(c)}.csv</a>"
                          for c in f.csvs)
        parts.append(
            f"<figure id=\"fig-{f.key}\"><img src=\"{html.escape(f.key)}.png\" "
            f"alt=\"{html.escape(f.title)}\" width=\"{f.size[0]}\" height=\"{f.size[1]}\">"
            f"<figcaption><b>{html.escape(f.title)}.</b> {html.escape(f.caption)} "
            f"Data: {links}.</figcaption></figure>")
    parts.append("</section>")
    return "\n".join(parts)


def absent_html(absent: Sequence[tuple[str, str]]) -> str:
    """The list of sections left out and why (empty text when none)."""
    if not absent:
        return ""
    return ("<h2 id=\"absent\">Not in this report</h2><ul class=\"absent\">"
            + "".join(f"<li><b>{html.escape(a)}</b>: {html.escape(why)}</li>"
                      for a, why in absent) + "</ul>")


def write_figures(out: Path, sections: Sequence[Section]) -> set[str]:
    """Write every figure's PNG and CSVs of ``sections`` into ``out`` (atomically); returns
    the file names written."""
    written: set[str] = set()
    for s in sections:
        for f in s.figures:
            write_bytes_atomic(out / f"{f.key}.png", f.png)
            written.add(f"{f.key}.png")
            for stem, text in f.csvs.items():
                write_text_atomic(out / f"{stem}.csv", text)
                written.add(f"{stem}.csv")
    return written


# ------------------------------------------------------------------------------ run folders
#: A run's (or a sweep's) report folder, and the page in it.
REPORT_DIR = "report"
INDEX = "index.html"
#: A sweep folder's results table (one row per item; :mod:`arm_bringup.sweep` writes it).
SWEEP_TABLE = "results.csv"
#: A run's own rows of ``arm study bounce``, in this folder beside its report.
BOUNCE_DIR = "bounce"
BOUNCE_CSV = "bounce.csv"
#: A run's own rows of ``arm study stability``, likewise.
STABILITY_DIR = "stability"
STABILITY_CSV = "stability.csv"
#: A run's instants with and without the airframe's acceleration (``arm study airframe``).
AIRFRAME_DIR = "airframe"
AIRFRAME_CSV = "airframe.csv"


def is_run(path: str | Path) -> bool:
    """A bag directory (its ``metadata.yaml``) or an .mcap file."""
    p = Path(path)
    return (p.is_dir() and (p / "metadata.yaml").is_file()) or p.suffix == ".mcap"


def is_sweep(path: str | Path) -> bool:
    """A sweep folder of ``arm process`` (it holds :data:`SWEEP_TABLE`)."""
    return (Path(path) / SWEEP_TABLE).is_file()


def report_dir(run: str | Path) -> Path:
    """Where a run's report goes: ``<bag dir>/report``; for a bare ``.mcap`` file
    ``<file stem>_report`` beside it."""
    run = Path(run)
    if run.is_file():
        return run.with_name(f"{run.stem}_{REPORT_DIR}")
    return run / REPORT_DIR


def sweep_report_dir(folder: str | Path) -> Path:
    """Where a sweep's comparison page goes: ``<sweep folder>/report``."""
    return Path(folder) / REPORT_DIR


def _run_file(run: str | Path, folder: str, name: str) -> Path:
    """``<bag dir>/<folder>/<name>``; for a bare ``.mcap`` file ``<file stem>_<folder>/<name>``
    beside it."""
    run = Path(run)
    if run.is_file():
        return run.with_name(f"{run.stem}_{folder}") / name
    return run / folder / name


def bounce_csv(run: str | Path) -> Path:
    """Where a run's own rows of ``arm study bounce`` go (what its report reads):
    ``<bag dir>/bounce/bounce.csv``; for a bare ``.mcap`` file in ``<file stem>_bounce/``."""
    return _run_file(run, BOUNCE_DIR, BOUNCE_CSV)


def stability_csv(run: str | Path) -> Path:
    """Where a run's own rows of ``arm study stability`` go (what its report reads):
    ``<bag dir>/stability/stability.csv`` (``<file stem>_stability/`` for an .mcap file)."""
    return _run_file(run, STABILITY_DIR, STABILITY_CSV)


def airframe_csv(run: str | Path) -> Path:
    """Where ``arm study airframe`` writes a run's comparison (what its report reads):
    ``<bag dir>/airframe/airframe.csv`` (``<file stem>_airframe/`` for an .mcap file)."""
    return _run_file(run, AIRFRAME_DIR, AIRFRAME_CSV)
