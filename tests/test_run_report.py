"""`arm report`: the HTML page, PNGs and CSVs of a run, from its bag alone (issue 11 item 3).

Bags are made with the batch path on the shipped sample's first seconds, the impedance stage
given frozen instants every second (0.5, 1.5, 2.5 s) so a short run has several. Every CSV is
compared with a direct decode of the bag; the page is opened in headless Chromium (Debian's
``chromium``, installed here when missing and apt-get is available), whose dumped DOM says
whether every ``<img>`` loaded (the page marks them, ``naturalWidth > 0``).
"""

from __future__ import annotations

import csv
import dataclasses
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from conftest import bag_payloads, png_size, short_log

from arm_bringup.batch import import_to_bag, process
from arm_bringup.cli.main import main as arm_main
from arm_bringup.run_stats import analyse
from arm_bringup.stages import PIPELINE, Pipeline, StageEntry
from arm_bringup.studies.report import impedance as report_impedance
from arm_bringup.studies.report.lever import percent
from arm_bringup.studies.report.page import write_report
from arm_bringup.studies.report.payloads import read_payloads
from arm_bringup.studies.report.plots import sig
from arm_bringup.studies.report.run_data import read_run
from arm_pipeline import topics as T
from arm_pipeline.codecs import collective, dynamics, impedance
from arm_rostools.bags import BagReader, BagWriter, verify

# every test here runs the pipeline on a log first, or an arm command
pytestmark = pytest.mark.integration

CHROMIUM = Path("/usr/bin/chromium")
#: 3 s of the sample (100 Hz rows): 3001 samples at 1 kHz
ROWS = 301


def _pipeline(**impedance_parameters) -> Pipeline:
    """The pipeline with the impedance stage's instants every 1 s from 0.5 s (+ parameters)."""
    ik, dyn, imp = PIPELINE.entries
    return Pipeline((ik, dyn, StageEntry(imp.stage, dict(imp.node), {
        **dict(imp.parameters), "frozen_first": 0.5, "frozen_period": 1.0,
        **impedance_parameters})))


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    return short_log(tmp_path_factory.mktemp("log"), ROWS)


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory, log) -> Path:
    return process(log, tmp_path_factory.mktemp("run") / "bag", pipeline=_pipeline()).output


@pytest.fixture(scope="module")
def report(run_bag) -> Path:
    return write_report(run_bag)


class _Page(HTMLParser):
    """The ``<img>`` sources, ``<a>`` targets and element ids of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str]] = []
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.images.append(a)
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])


def _page(index: Path) -> _Page:
    p = _Page()
    p.feed(index.read_text())
    return p


def _csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def _column(path: Path, name: str) -> np.ndarray:
    header, rows = _csv(path)
    j = header.index(name)
    return np.array([float(r[j]) for r in rows])


# ------------------------------------------------------------------------------ the page
def test_every_image_is_a_whole_png_and_every_csv_is_linked(report):
    page = _page(report)
    out = report.parent
    assert len(page.images) == 10, [i["src"] for i in page.images]
    for img in page.images:
        path = out / img["src"]
        assert img["src"] == path.name and path.suffix == ".png"  # relative, in the folder
        w, h = png_size(path)
        assert 600 <= w <= 1400 and 300 <= h <= 1200, (path.name, w, h)
        assert (int(img["width"]), int(img["height"])) == (w, h)
        assert img["alt"]
    csvs = [link for link in page.links if link.endswith(".csv")]
    assert sorted(csvs) == sorted(p.name for p in out.glob("*.csv"))
    assert {"summary", "lever", "kinematics", "dynamics", "impedance"} <= page.ids
    assert "tlam" not in page.ids  # no TLAM level in this run
    text = report.read_text()
    assert "<script" in text and "http" not in text.replace("http-equiv", "")  # self-contained
    assert "Not in this report" in text and "TLAM" in text


def test_the_csvs_hold_what_the_bag_holds(run_bag, report):
    out = report.parent
    msgs = bag_payloads(run_bag, [T.COLLECTIVE, T.JOINT_TORQUES, T.MUSCLE_ACTIVATIONS,
                                  T.IMPEDANCE_LEVER, T.IMPEDANCE_STIFFNESS])
    lever = [collective.decode(d) for d in msgs[T.COLLECTIVE]]
    assert np.array_equal(_column(out / "lever.csv", "angle [rad]"), [s.angle for s in lever])
    assert np.array_equal(_column(out / "lever.csv", "t [s]"),
                          np.array([s.stamp_ns for s in lever]) * 1e-9)

    torques = [dynamics.decode(d, T.JOINT_TORQUES) for d in msgs[T.JOINT_TORQUES]]
    name = torques[0].names[3]
    assert np.array_equal(_column(out / "joint_torques.csv", f"{name} torque [N m]"),
                          [v.effort[3] for v in torques])

    # the lever model at each instant, and the impedance matrices
    models = [impedance.decode_lever(d) for d in msgs[T.IMPEDANCE_LEVER]]
    assert len(models) == 3
    csv_path = out / "lever_impedance.csv"
    assert np.array_equal(_column(csv_path, "t [s]"), [m.stamp_ns * 1e-9 for m in models])
    assert np.array_equal(_column(csv_path, "k_lever [N m/rad]"), [m.stiffness for m in models])
    assert np.array_equal(_column(csv_path, "r_lever [N m s/rad]"), [m.damping for m in models])
    assert np.array_equal(_column(csv_path, "damping_ratio [-]"),
                          [m.damping_ratio for m in models])
    stiffness = [impedance.decode_matrix(d, T.IMPEDANCE_STIFFNESS)[1]
                 for d in msgs[T.IMPEDANCE_STIFFNESS]]
    assert np.array_equal(_column(out / "impedance_matrices.csv", "K[ry,ry] [N m/rad]"),
                          [k[4, 4] for k in stiffness])
    eig = np.linalg.eigvalsh([0.5 * (k + k.T) for k in stiffness])
    assert np.allclose(_column(out / "impedance_eigenvalues.csv", "K eigenvalue 6 [SI]"),
                       eig[:, 5], rtol=1e-12)
    # every linearisation term, and the instants the full stiffness leaves unstable flagged
    tables = [impedance.decode_variants(d) for d in
              bag_payloads(run_bag, [T.IMPEDANCE_VARIANTS])[T.IMPEDANCE_VARIANTS]]
    terms = out / "linearisation_terms.csv"
    for variant in impedance.VARIANT_ROWS:
        assert np.array_equal(_column(terms, f"k_lever_{variant} [N m/rad]"),
                              [t.value(variant, "k_lever") for t in tables])
    full = np.array([t.value("full", "lowest_stiffness") for t in tables])
    assert np.array_equal(_column(terms, "lowest_stiffness_full [N m/rad]"), full)
    assert np.array_equal(_column(terms, "statically_stable_full"), full > 0)
    assert np.array_equal(_column(terms, "k_lever_intrinsic [N m/rad]"),
                          _column(csv_path, "k_lever [N m/rad]"))
    unstable = int(np.count_nonzero(full <= 0))
    assert unstable >= 1  # the shipped sample's first seconds: the full lever k is negative
    assert f"At {unstable} of them the arm is not statically stable" in report.read_text()

    # the most active muscles and their mean activation
    acts = [dynamics.decode(d, T.MUSCLE_ACTIVATIONS) for d in msgs[T.MUSCLE_ACTIVATIONS]]
    a = np.array([v.position for v in acts])
    header, rows = _csv(out / "muscles_mean.csv")
    assert [r[1] for r in rows] == list(acts[0].names)
    mean = np.array([float(r[header.index("mean activation [-]")]) for r in rows])
    assert np.allclose(mean, a.mean(axis=0), rtol=1e-12, atol=0)
    top = np.argsort(-a.mean(axis=0))[:5]
    text = report.read_text()
    for i in top:
        assert f"{sig(a.mean(axis=0)[i])}" in text  # the summary's most active muscles
    groups = {r[1]: r[3] for r in rows}
    header, _ = _csv(out / "activations_shoulder.csv")
    shown = [h[:-len(" activation [-]")] for h in header if h.endswith(" activation [-]")]
    ranked = [n for n in np.array(acts[0].names)[np.argsort(-a.mean(axis=0))]
              if groups[n] == "shoulder"]
    assert shown == ranked[:5]
    j = acts[0].names.index(shown[0])
    assert np.array_equal(_column(out / "activations_shoulder.csv", f"{shown[0]} activation [-]"),
                          a[:, j])


def test_the_summary_states_the_run(run_bag, report):
    text = report.read_text()
    reader = BagReader(run_bag)
    assert "collective_pilot" in text and "collective" in text
    assert f"{ROWS * 10 - 9} on /inceptor/collective" in text  # 3001 samples
    for t in reader.topics:
        assert re.search(rf"<td>{re.escape(t.name)}</td><td>[^<]*</td><td>{t.count}</td>", text)
    assert "mean lever stiffness k" in text and "N m/rad" in text


def test_a_report_folder_inside_the_bag_leaves_it_a_valid_bag(run_bag, report):
    assert report.parent == run_bag / "report"
    result = verify(run_bag)
    assert result.ok, result.text()
    assert sum(BagReader(run_bag).topic(t).count for t in (T.COLLECTIVE,)) == ROWS * 10 - 9


def _summary(index: Path) -> dict[str, str]:
    """The summary table of a page: what -> value (unescaped)."""
    import html as html_mod
    table = re.search(r'<table class="summary">(.*?)</table>', index.read_text(), re.S)
    return {html_mod.unescape(k): html_mod.unescape(v) for k, v in
            re.findall(r'<th scope="row">(.*?)</th><td>(.*?)</td>', table.group(1))}


def _summary_csv(out: Path) -> dict[str, str]:
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1
    return rows[0]


def test_a_batch_runs_summary_has_its_drops_says_batch_and_has_one_precision(run_bag, report):
    rows = _summary(report)
    assert rows["dropped samples"].startswith("none: every per-sample topic has all 3001 "
                                              "input samples")
    assert rows["dropped samples"].endswith("the stages' own count: 0")
    assert rows["latency"].startswith("none: a batch run (arm process)")
    assert rows["real-time factor"].startswith("none: a batch run")
    row = _summary_csv(report.parent)
    assert row["run"] == "batch" and row["samples"] == "3001"
    assert row["dropped samples (most on one per-sample topic)"] == "0"
    assert row["dropped by the stages"] == "0"
    assert row["real-time factor [-]"] == "" and row["latency pipeline p99 [ms]"] == ""
    k = [m.stiffness for m in map(impedance.decode_lever,
                                  bag_payloads(run_bag, [T.IMPEDANCE_LEVER])[T.IMPEDANCE_LEVER])]
    assert float(row["mean k_lever [N m/rad]"]) == pytest.approx(np.mean(k), rel=1e-12)
    assert rows["mean lever stiffness k"] == f"{sig(np.mean(k))} N m/rad"
    # every measured number of the table has 4 significant digits (one precision)
    numbers = [n for key, v in rows.items() if key not in ("bag", "input")
               for n in re.findall(r"(?<![\w.])\d+\.\d+(?:e[+-]\d+)?", v)]
    assert len(numbers) > 10
    for n in numbers:
        digits = n.split("e")[0].replace(".", "").lstrip("0")
        assert len(digits) == 4 or (float(n) == 0.0 and n == "0.000"), n


def _relived(bag: Path, out: Path, rtf: float, dropped: set[int]) -> Path:
    """The bag as a live run would have recorded it: every message published at wall time
    ``stamp / rtf + 2 s`` plus a per-stage delay (IK 0.8 ms, dynamics 2.1-2.3 ms, impedance
    30 ms) and received 0.3 ms later; the activations of the samples ``dropped`` (stamp
    indices) lost."""
    reader = BagReader(bag)
    delay_ms = {T.COLLECTIVE: 0.0, T.JOINT_STATES: 0.8, T.JOINT_KINEMATICS: 0.8,
                T.MARKERS: 0.9, T.JOINT_TORQUES: 2.1, T.MUSCLE_ACTIVATIONS: 2.2,
                T.RESERVE_TORQUES: 2.3}
    with BagWriter(out, custom_metadata=reader.custom_metadata) as w:
        for t in reader.topics:
            w.add_topic(t.name, t.type, t.offered_qos_profiles)
        for m in reader.messages():
            stamp = m.log_time_ns  # a batch bag logs every message at its sample time
            k = stamp // 1_000_000
            if m.topic == T.MUSCLE_ACTIVATIONS and k in dropped:
                continue
            jitter = 0.1 * (k % 3) if m.topic == T.JOINT_TORQUES else 0.0
            publish = int(stamp / rtf) + 2_000_000_000 + int(
                (delay_ms.get(m.topic, 30.0) + jitter) * 1e6)
            w.write(m.topic, m.data, publish + 300_000, publish)
    return out


def test_a_live_runs_summary_has_its_drops_latency_and_real_time_factor(run_bag, tmp_path):
    live = _relived(run_bag, tmp_path / "live", 0.8, {100, 101, 102, 103})
    index = write_report(live, tmp_path / "out")
    run = read_run(live)
    expected = analyse(live).latencies  # what arm run prints for this bag
    assert run.timing is not None and not run.timing.batch
    assert [(x.stage, x.samples) for x in run.timing.latencies] == \
        [(x.stage, x.samples) for x in expected] and len(expected) >= 3
    for got, want in zip(run.timing.latencies, expected):
        assert got.p50_ms == pytest.approx(want.p50_ms, abs=1e-9)
        assert got.p99_ms == pytest.approx(want.p99_ms, abs=1e-9)
    by_stage = {x.stage: x for x in expected}
    assert by_stage["arm_ik"].p50_ms == pytest.approx(0.8, abs=1e-6)
    assert by_stage["pipeline"].p99_ms == pytest.approx(2.3, abs=1e-6)  # 2.1 + 0.2 jitter
    assert run.timing.real_time_factor == pytest.approx(0.8, rel=1e-9)
    assert run.timing.dropped[T.MUSCLE_ACTIVATIONS] == 4
    assert run.timing.dropped[T.JOINT_TORQUES] == 0

    rows = _summary(index)
    assert rows["dropped samples"].startswith(f"{T.MUSCLE_ACTIVATIONS} 4 of 3001")
    assert rows["real-time factor"].startswith("0.8000 ")
    assert (f"whole pipeline {sig(by_stage['pipeline'].p50_ms)} / "
            f"{sig(by_stage['pipeline'].p99_ms)} ms") in rows["latency (p50 / p99)"]
    row = _summary_csv(index.parent)
    assert row["run"] == "live"
    assert row["dropped samples (most on one per-sample topic)"] == "4"
    assert float(row["real-time factor [-]"]) == pytest.approx(0.8, rel=1e-9)
    for x in expected:
        assert float(row[f"latency {x.stage} p50 [ms]"]) == x.p50_ms
        assert float(row[f"latency {x.stage} p99 [ms]"]) == x.p99_ms


def test_the_indexed_reader_reads_what_every_message_holds(run_bag, tmp_path):
    topics = [t.name for t in BagReader(run_bag).topics]
    copies = {"plain": run_bag, "lz4": _lz4_mcap(run_bag, tmp_path / "lz4.mcap")}
    for name, kwargs in (("zstd", {"compression": "zstd"}),
                         ("split", {"split_size_bytes": 1 << 21, "chunk_size": 1 << 16})):
        reader = BagReader(run_bag)
        with BagWriter(tmp_path / name, custom_metadata=reader.custom_metadata, **kwargs) as w:
            for t in reader.topics:
                w.add_topic(t.name, t.type, t.offered_qos_profiles)
            for m in reader.messages():
                w.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
        copies[name] = tmp_path / name
    assert len(BagReader(copies["split"]).files) > 1
    reference = read_run(run_bag, indexed=False)
    for name, bag in copies.items():
        reader = BagReader(bag)
        found = read_payloads(reader.files, topics)
        assert found is not None, name
        every: dict[str, list] = {t: [] for t in topics}
        for m in reader.messages(ordered=False):
            every[m.topic].append(m)
        for t in topics:
            p = found[t]
            assert [p.message(i) for i in range(len(p))] == [m.data for m in every[t]], (name, t)
            assert p.log_ns.tolist() == [m.log_time_ns for m in every[t]]
            assert p.publish_ns.tolist() == [m.publish_time_ns for m in every[t]]
        # a bare .mcap file has no metadata.yaml: no custom metadata
        _same(read_run(bag), reference, name, skip=("path", "metadata", "duration_s")
              if name == "lz4" else ("path",))


def _lz4_mcap(bag: Path, path: Path) -> Path:
    """The bag's messages in one bare .mcap file with lz4-compressed chunks (as rosbag2's
    MCAP plugin can write them; the project's writer writes none or zstd)."""
    from mcap.writer import CompressionType, Writer

    reader = BagReader(bag)
    schemas = reader.schemas()
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="test_run_report")
        channels = {}
        for t in reader.topics:
            encoding, data = schemas[t.type]
            sid = w.register_schema(t.type, encoding, data)
            channels[t.name] = w.register_channel(t.name, "cdr", sid)
        for i, m in enumerate(reader.messages()):
            w.add_message(channels[m.topic], m.log_time_ns, m.data, m.publish_time_ns, i)
        w.finish()
    return path


def _same(a, b, where: str, skip: tuple[str, ...] = ("path",)) -> None:
    """Two RunData (or parts) equal field by field, arrays exactly (``skip`` aside)."""
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            if f.name not in skip:
                _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), where
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    else:
        assert a == b or (a != a and b != b), (where, a, b)


def _data_line(ax, values: np.ndarray):
    """The one line of ``ax`` that draws ``values`` (not the mean, not the instant marks)."""
    (line,) = [x for x in ax.get_lines() if len(x.get_ydata()) == len(values)
               and np.array_equal(x.get_ydata(), values)]
    return line


def test_the_lever_impedance_is_drawn_as_markers_under_the_lever_position(run_bag):
    run = read_run(run_bag)
    imp = run.impedance
    t = imp.t
    fig = report_impedance.lever_impedance_plot(run)
    lever_ax, *axes = fig.axes
    values = [imp.lever_value("k_lever"), imp.lever_value("r_lever"),
              imp.lever_value("natural_frequency") / (2 * np.pi),
              imp.lever_value("damping_ratio")]
    for ax, v in zip(axes, values, strict=True):  # markers at the instants, no line between
        line = _data_line(ax, v)
        assert line.get_marker() == "o" and line.get_linestyle() == "None"
        assert np.array_equal(line.get_xdata(), t)
    # the lever's position on the same time axis, at the same place on the page
    for ax in axes:
        assert lever_ax.get_shared_x_axes().joined(lever_ax, ax)
        assert ax.get_position().x0 == lever_ax.get_position().x0
        assert ax.get_position().x1 == lever_ax.get_position().x1
    trace, at = lever_ax.get_lines()[:2]
    assert np.array_equal(trace.get_ydata(), percent(run.lever.angle))  # 3001: every sample
    assert at.get_linestyle() == "None"
    assert np.array_equal(at.get_ydata(), percent(np.interp(t, run.lever.t, run.lever.angle)))
    assert "lever position" in lever_ax.get_ylabel()
    # dense instants (every 20 samples) are joined
    dense = dataclasses.replace(imp, t=np.array([0.5, 0.52, 0.54]))
    fig = report_impedance.lever_impedance_plot(dataclasses.replace(run, impedance=dense))
    line = _data_line(fig.axes[1], values[0])
    assert line.get_marker() == "o" and line.get_linestyle() == "-"


def test_the_stiffness_ellipses_are_side_by_side_at_one_stated_scale(run_bag):
    run = read_run(run_bag)
    fig, bar, shown = report_impedance.ellipses_plot(run)
    assert list(shown) == [0, 1, 2]
    times = [sig(x) for x in run.impedance.t]
    fig.canvas.draw()
    rows = [ax for ax in fig.axes if ax.get_title(loc="left").startswith("projection on")]
    assert [ax.get_title(loc="left").split(":")[0] for ax in rows] == \
        ["projection on x-z (sagittal)", "projection on x-y (horizontal)",
         "projection on y-z (frontal)"]
    for ax in rows:
        boxes = [p.get_window_extent() for p in ax.patches]  # one filled ellipse per instant
        assert len(boxes) == len(shown)
        for left, right in zip(boxes, boxes[1:]):  # in time order, none overlapping
            assert left.x1 < right.x0
        for box in boxes:  # each visible: at least 30 px along its longer side
            assert max(box.width, box.height) >= 30
        texts = [x.get_text() for x in ax.texts]
        assert f"{sig(bar)} N/m" in texts and [f"{x} s" for x in times] == \
            [x for x in texts if x.endswith(" s")]
    (legend,) = fig.legends
    labels = [x.get_text() for x in legend.get_texts()]
    assert [x.split(":")[0] for x in labels] == [f"t = {x} s" for x in times]
    assert all(x.endswith(" N/m") for x in labels)
    assert f"bar: {sig(bar)} N/m" in fig.get_suptitle()


def test_arm_report_prints_what_it_wrote(run_bag, tmp_path, capsys):
    out = tmp_path / "printed"
    assert arm_main(["report", str(run_bag), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert printed.count("\n") == 1
    pngs, csvs = len(list(out.glob("*.png"))), len(list(out.glob("*.csv")))
    assert (pngs, csvs) == (10, 12)
    assert printed.startswith(f"wrote {out / 'index.html'}: {pngs} figures (PNG) and {csvs} "
                              "CSVs, ")
    size = sum(p.stat().st_size for p in out.iterdir())
    assert f", {size / 1e6:.1f} MB in all, in " in printed


#: The three reports of one bag, written in a fresh process: forked workers are used only
#: by a process without other threads, and the pytest process may hold some of earlier tests.
_THREE_REPORTS = """
import sys
from pathlib import Path
from arm_bringup.studies.report.page import Speed, write_report
bag, tmp = Path(sys.argv[1]), Path(sys.argv[2])
assert Speed(workers=2).processes(10) == 2, "the parallel report must use the workers"
for name, speed in (("parallel", Speed(workers=2)), ("serial", Speed(workers=1)),
                    ("baseline", Speed.baseline())):
    write_report(bag, tmp / name, speed=speed)
"""


def test_the_report_is_the_same_bytes_in_parallel_serially_and_on_the_old_path(run_bag,
                                                                              tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _THREE_REPORTS, str(run_bag), str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    written = {name: {p.name: p.read_bytes() for p in sorted((tmp_path / name).iterdir())}
               for name in ("parallel", "serial", "baseline")}
    assert len(written["parallel"]) == 23
    # 3001 samples: short enough that no trace is decimated, so the PNGs match too
    assert written["parallel"] == written["serial"] == written["baseline"]


# ------------------------------------------------------------------------------ in a browser
@pytest.fixture(scope="session")
def chromium() -> Path:
    """Debian's chromium: installed with apt-get when missing (skips only where it cannot)."""
    if not CHROMIUM.exists():
        apt = shutil.which("apt-get")
        if apt is None:
            pytest.skip("headless Chromium is needed (/usr/bin/chromium) and apt-get is not "
                        "available to install Debian's chromium package")
        install = [apt, "install", "-y", "--no-install-recommends", "chromium"]
        done = subprocess.run(install, capture_output=True, text=True)
        if done.returncode != 0:
            subprocess.run([apt, "update"], capture_output=True)
            done = subprocess.run(install, capture_output=True, text=True)
        if done.returncode != 0 or not CHROMIUM.exists():
            pytest.skip("cannot install Debian's chromium package: "
                        + (done.stderr.strip().splitlines() or ["apt-get failed"])[-1])
    return CHROMIUM


def _browser(chromium: Path, index: Path, *args: str) -> str:
    done = subprocess.run([str(chromium), "--headless", "--disable-gpu", "--no-sandbox",
                           "--virtual-time-budget=10000", *args, index.resolve().as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def _loaded(dom: str) -> tuple[list[str], str]:
    marks = re.findall(r"<img[^>]*\bdata-loaded=\"(\w+)\"", dom)
    body = re.search(r"<body[^>]*\bdata-images-loaded=\"([^\"]*)\"", dom)
    return marks, body.group(1) if body else ""


def test_the_page_loads_every_figure_in_headless_chromium(chromium, report, tmp_path):
    n = len(_page(report).images)
    shot = report.parent / "screenshot.png"
    _browser(chromium, report, f"--screenshot={shot}", "--window-size=1200,3000")
    assert png_size(shot) == (1200, 3000)
    marks, body = _loaded(_browser(chromium, report, "--dump-dom"))
    assert marks == ["yes"] * n and body == f"{n}/{n}"
    # and the check can fail: the same page with one figure missing and one not a PNG (a
    # truncated PNG still loads in a browser, its header gives the size: png_size checks that)
    broken = tmp_path / "broken"
    shutil.copytree(report.parent, broken)
    (broken / "lever_impedance.png").unlink()
    (broken / "joint_angles.png").write_bytes(b"not a PNG")
    marks, body = _loaded(_browser(chromium, broken / "index.html", "--dump-dom"))
    assert sorted(marks) == ["no"] * 2 + ["yes"] * (n - 2) and body == f"{n - 2}/{n}"


# ------------------------------------------------------------------------------ other runs
@pytest.mark.slow
def test_a_run_with_a_tlam_level_gets_its_section(tmp_path, log):
    bag = process(log, tmp_path / "bag", pipeline=_pipeline(tlam_level=0.5)).output
    index = write_report(bag, tmp_path / "out")
    assert "tlam" in _page(index).ids
    reports = []
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    from arm_pipeline.diagnostics import read_status
    for data in bag_payloads(bag, [T.DIAGNOSTICS])[T.DIAGNOSTICS]:
        msg = deserialize_message(data, DiagnosticArray)
        for s in msg.status:
            r = read_status(msg, s.name)
            if s.name.startswith("arm_impedance") and "tlam_k_max" in r.values:
                reports.append(r.values)
    by_time = {float(v["instant_time"]): v for v in reports}
    assert len(by_time) == 3
    t = _column(index.parent / "tlam.csv", "t [s]")
    gain = _column(index.parent / "tlam.csv", "tr K / tr K(a_min) [-]")
    assert list(t) == sorted(by_time)
    assert list(gain) == [float(by_time[x]["tlam_mean_stiffness_gain"]) for x in t]
    assert all(g > 1.0 for g in gain)


@pytest.mark.slow
def test_a_run_without_the_impedance_stage_reports_without_it(tmp_path, log):
    bag = process(log, tmp_path / "bag", pipeline=Pipeline(PIPELINE.entries[:2])).output
    index = write_report(bag, tmp_path / "out")
    page = _page(index)
    assert {"lever", "kinematics", "dynamics"} <= page.ids
    assert "impedance" not in page.ids and "tlam" not in page.ids
    assert len(page.images) == 6
    for img in page.images:
        png_size(index.parent / img["src"])
    assert not (index.parent / "lever_impedance.png").exists()
    text = index.read_text()
    assert "no messages on /arm/impedance/lever" in text

    # a bag of the input alone (arm import-log): the lever trace only
    only, _ = import_to_bag(log, tmp_path / "input")
    index = write_report(only, tmp_path / "out")  # the same folder: stale figures go
    page = _page(index)
    assert [i["src"] for i in page.images] == ["lever.png"]
    assert sorted(p.name for p in index.parent.glob("*.png")) == ["lever.png"]
    assert "no IK stage in this run" in index.read_text()


# ------------------------------------------------------------------------------ bad input
def _arm(argv, capsys) -> tuple[int, str]:
    code = arm_main(argv)
    err = capsys.readouterr().err
    return code, err


def test_bad_input_is_one_line_and_exit_2(tmp_path, log, run_bag, capsys):
    only, _ = import_to_bag(log, tmp_path / "input")
    assert _arm(["report", str(only), "-o", str(tmp_path / "ok")], capsys)[0] == 0
    assert (tmp_path / "ok" / "index.html").exists()

    cases = {}
    cases["missing"] = tmp_path / "missing"
    (tmp_path / "empty").mkdir()
    cases["not a bag"] = tmp_path / "empty"
    text = tmp_path / "log.csv"
    text.write_text("time,collective_percent\n0,0\n")
    cases["not mcap"] = text
    other = tmp_path / "other"
    with BagWriter(other) as w:
        w.add_topic("/chatter", "std_msgs/msg/String")
        w.write("/chatter", b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00\x00", 1, 1)
    cases["no pipeline topic"] = other
    corrupt = tmp_path / "corrupt"
    shutil.copytree(run_bag, corrupt, ignore=shutil.ignore_patterns("report"))
    mcap = next(corrupt.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:len(mcap.read_bytes()) // 2])
    cases["corrupt"] = corrupt
    for what, path in cases.items():
        code, err = _arm(["report", str(path), "-o", str(tmp_path / "out")], capsys)
        assert code == 2, what
        assert err.startswith("arm: error: ") and err.count("\n") == 1, (what, err)
    assert "not a run of the pipeline" in _arm(["report", str(other)], capsys)[1]
