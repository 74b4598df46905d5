"""Logs as users have them (issue 11 item 5): CSV files with other column names (a column
mapping) and MATLAB .mat logs, v5 (scipy.io.savemat) and v7.3 (HDF5, written here with h5py
the way MATLAB lays it out), import to the same bag as the equivalent standard CSV; bad
inputs get the same strict checks and one-line errors, and exit 2 through the CLI.

Fast tier: short logs (the shipped sample's first 3 s), bags written without a ROS graph; the
whole 60 s sample once, marked slow."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.io

from arm_bringup.batch import import_to_bag
from arm_bringup.cli.main import main as arm_main
from arm_bringup.errors import LogFormatError, ParameterError
from arm_bringup.inputs import load_log_play_source, read_collective
from arm_bringup.logs import import_log

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
STANDARD_HEADER = "time,collective_percent,airframe_z_m"

#: The metadata keys that describe the file read (they differ between formats and names);
#: every other key (rate, filter, samples, times, limits...) must be equal.
SOURCE_KEYS = {"source_path", "source_file", "source_sha256", "provenance", "source_format",
               "time_column", "collective_column", "airframe_column", "column_mapping",
               "ignored_columns"}


# --------------------------------------------------------------------------- helpers

def sample_lines(rows: int | None = 300) -> tuple[list[str], list[str]]:
    """The shipped sample's comment lines and its first ``rows`` data rows (100 Hz)."""
    lines = SAMPLE.read_text().splitlines()
    h = lines.index(STANDARD_HEADER)
    data = lines[h + 1:]
    return lines[:h], data[:rows] if rows is not None else data


def sample_arrays(rows: int | None = 300) -> dict[str, np.ndarray]:
    """The sample's columns parsed as the CSV reader parses them (float() of each cell)."""
    _, data = sample_lines(rows)
    cells = np.array([[float(c) for c in line.split(",")] for line in data])
    return {"t": cells[:, 0], "collective_percent": cells[:, 1], "airframe_z_m": cells[:, 2]}


def write_csv(path: Path, header: str, rows: int | None = 300) -> Path:
    """The sample's comments and rows under another header line (same cells, same bytes)."""
    comments, data = sample_lines(rows)
    path.write_text("\n".join([*comments, header, *data]) + "\n")
    return path


def save_v73(path: Path, variables: dict[str, np.ndarray], struct: str | None = None,
             column: bool = True) -> Path:
    """A MATLAB v7.3 file as MATLAB writes one: HDF5 behind a 512-byte user block with the
    MAT header, each double array a dataset with MATLAB_class, its dims reversed (MATLAB is
    column-major: an Nx1 column is an HDF5 (1, N) dataset); a struct is a group."""
    with h5py.File(path, "w", userblock_size=512) as f:
        target = f
        if struct is not None:
            target = f.create_group(struct)
            target.attrs["MATLAB_class"] = np.bytes_("struct")
        for name, values in variables.items():
            v = np.asarray(values, dtype=float)
            d = target.create_dataset(name, data=v.reshape(1, -1) if column else v.reshape(-1, 1))
            d.attrs["MATLAB_class"] = np.bytes_("double")
    header = (b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 15 2026 "
              b"HDF5 schema 1.00 .")
    with open(path, "r+b") as f:
        f.write(header.ljust(116) + bytes(8) + b"\x00\x02IM")
    return path


def save_v5(path: Path, variables: dict, **kwargs) -> Path:
    scipy.io.savemat(path, variables, **kwargs)
    return path


def bag_contents(log: Path, out: Path, **kwargs) -> tuple[list[tuple], dict[str, str]]:
    """Every message of the bag ``arm import-log`` writes (topic, bytes, log and publish time)
    and its custom metadata."""
    from arm_rostools.bags import BagReader

    path, _ = import_to_bag(log, out, **kwargs)
    bag = BagReader(path)
    messages = [(m.topic, bytes(m.data), m.log_time_ns, m.publish_time_ns)
                for m in bag.messages()]
    return messages, bag.custom_metadata


def assert_same_bag(a: tuple[list, dict], b: tuple[list, dict]) -> None:
    msgs_a, meta_a = a
    msgs_b, meta_b = b
    assert len(msgs_a) == len(msgs_b) > 0
    # the logs here have the airframe's displacement: its acceleration is imported beside
    assert {m[0] for m in msgs_a} == {"/inceptor/collective", "/airframe/acceleration"}
    assert msgs_a == msgs_b  # byte-identical payloads, same stamps
    assert SOURCE_KEYS <= set(meta_a) and set(meta_a) == set(meta_b)
    others = set(meta_a) - SOURCE_KEYS
    assert {"rate_hz", "samples", "raw_samples", "raw_t_end_s", "filter"} <= others
    assert {k: meta_a[k] for k in others} == {k: meta_b[k] for k in others}


def error_of(path: Path, **kwargs) -> str:
    with pytest.raises(LogFormatError) as info:
        import_log(path, **kwargs)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: ")
    return msg


@pytest.fixture(scope="module")
def standard(tmp_path_factory):
    """The equivalent standard CSV (sample, first 3 s) and its bag."""
    tmp = tmp_path_factory.mktemp("standard")
    log = write_csv(tmp / "standard.csv", STANDARD_HEADER)
    return log, bag_contents(log, tmp / "bag")


# --------------------------------------------------------------------------- same bag

OTHER_HEADER = "T_SEC,Pedal,COLL_POS,Heave"
OTHER_MAPPING = {"time": "T_SEC", "collective_percent": "COLL_POS", "airframe_z_m": "Heave"}


def _other_csv(path: Path, rows: int | None = 300) -> Path:
    """The sample with other column names, another order and an extra column."""
    comments, data = sample_lines(rows)
    lines = []
    for k, row in enumerate(data):
        t, p, z = row.split(",")
        lines.append(f"{t},{k % 7},{p},{z}")
    path.write_text("\n".join([*comments, OTHER_HEADER, *lines]) + "\n")
    return path


def test_csv_with_other_column_names_imports_to_the_same_bag(tmp_path, standard):
    log = _other_csv(tmp_path / "other.csv")
    got = bag_contents(log, tmp_path / "bag", columns=OTHER_MAPPING)
    assert_same_bag(got, standard[1])
    meta = got[1]
    assert meta["column_mapping"] == "time=T_SEC,collective_percent=COLL_POS,airframe_z_m=Heave"
    assert (meta["time_column"], meta["collective_column"], meta["airframe_column"],
            meta["collective_field"], meta["ignored_columns"]) == (
        "t_sec", "coll_pos", "heave", "collective_percent", "pedal")


def test_mapping_gives_the_unit(tmp_path, standard):
    """collective_deg=LEVER_ANGLE: the column is read as degrees (same lever angles)."""
    arrays = sample_arrays()
    deg = 17.5 + arrays["collective_percent"] / 100.0 * 35.0
    lines = [f"{float(t)!r},{float(d)!r}" for t, d in zip(arrays["t"], deg)]
    log = tmp_path / "deg.csv"
    log.write_text("time,LEVER_ANGLE\n" + "\n".join(lines) + "\n")
    trace = import_log(log, columns={"collective_deg": "lever_angle"})
    ref = import_log(standard[0])
    np.testing.assert_allclose(trace.angle, ref.angle, rtol=0, atol=1e-14)
    assert trace.source["collective_field"] == "collective_deg"
    with pytest.raises(LogFormatError, match="wrong unit or mapping"):
        import_log(log, columns={"collective_rad": "LEVER_ANGLE"})  # degrees read as rad


@pytest.mark.parametrize("version", ["v5", "v7.3"])
@pytest.mark.parametrize("layout", ["variables", "struct"])
def test_mat_log_imports_to_the_same_bag(tmp_path, standard, version, layout):
    arrays = sample_arrays()
    path = tmp_path / "run.mat"
    if version == "v5":
        save_v5(path, arrays if layout == "variables" else {"log": arrays}, oned_as="column")
    else:
        save_v73(path, arrays, struct="log" if layout == "struct" else None)
    got = bag_contents(path, tmp_path / "bag")
    assert_same_bag(got, standard[1])
    meta = got[1]
    assert meta["source_format"] == ("MATLAB v5/v7 .mat (scipy.io.loadmat)" if version == "v5"
                                     else "MATLAB v7.3 .mat (HDF5, h5py)")
    assert meta["provenance"].startswith("MATLAB " + ("5.0" if version == "v5" else "7.3"))
    assert (meta["time_column"], meta["collective_column"]) == ("t", "collective_percent")


@pytest.mark.parametrize("version", ["v5", "v7.3"])
def test_mat_log_with_other_names_and_row_vectors(tmp_path, standard, version):
    """MATLAB names of the user's own, row vectors (1xN), an unrelated matrix and text."""
    a = sample_arrays()
    named = {"T_SEC": a["t"], "COLL_POS": a["collective_percent"], "Heave": a["airframe_z_m"]}
    path = tmp_path / "own.mat"
    if version == "v5":
        save_v5(path, {**named, "gains": np.eye(3), "pilot": "A. N. Other"}, oned_as="row")
    else:
        save_v73(path, named, column=False)
    got = bag_contents(path, tmp_path / "bag", columns=OTHER_MAPPING)
    assert_same_bag(got, standard[1])


def test_the_comparison_sees_one_changed_sample(tmp_path, standard):
    """The check above can fail: one collective value off by 1e-4 % gives other bytes."""
    a = sample_arrays()
    a["collective_percent"][150] += 1e-4
    got = bag_contents(save_v5(tmp_path / "off.mat", a), tmp_path / "bag")
    assert got[0] != standard[1][0]


@pytest.mark.slow
def test_whole_sample_as_mat_v73_and_renamed_csv_equal_the_shipped_csv(tmp_path):
    ref = bag_contents(SAMPLE, tmp_path / "ref")
    mat = save_v73(tmp_path / "sample.mat", sample_arrays(None))
    assert_same_bag(bag_contents(mat, tmp_path / "mat"), ref)
    csv = _other_csv(tmp_path / "other.csv", None)
    assert_same_bag(bag_contents(csv, tmp_path / "csv", columns=OTHER_MAPPING), ref)


# --------------------------------------------------------------------------- mapping errors

def test_mapping_errors_name_the_file(tmp_path):
    log = _other_csv(tmp_path / "other.csv", 10)
    line = len(sample_lines()[0]) + 1  # the header's line, after the sample's comments
    fields = "time, collective_percent, collective_deg, collective_rad, airframe_z_m"
    assert error_of(log, columns={"collective_pct": "COLL_POS"}) == (
        f"{log}: column mapping collective_pct=COLL_POS: unknown field 'collective_pct' "
        f"(fields: {fields})")
    assert error_of(log, columns={"collective_percent": "COLL", "time": "T_SEC"}) == (
        f"{log}: line {line}: column mapping collective_percent=COLL: no column 'COLL' in the "
        "file; the header has t_sec, pedal, coll_pos, heave")
    assert error_of(log, columns={"collective_percent": "COLL_POS",
                                  "airframe_z_m": "coll_pos"}) == (
        f"{log}: column mapping: fields collective_percent and airframe_z_m both name column "
        "'coll_pos'")
    assert error_of(log, columns={"collective_percent": "COLL_POS",
                                  "collective_deg": "Pedal"}) == (
        f"{log}: column mapping: two collective fields, collective_percent=COLL_POS and "
        "collective_deg=Pedal: map exactly one (its name gives the unit)")
    assert error_of(log, columns={"t": "T_SEC", "time": "Pedal"}) == (
        f"{log}: column mapping: field time given twice (t=T_SEC and time=Pedal)")


def test_a_mapped_column_does_not_hide_a_standard_one(tmp_path):
    log = tmp_path / "both.csv"
    log.write_text("time,COLL,collective_percent\n0,1,1\n0.01,1,1\n")
    assert error_of(log, columns={"collective_percent": "COLL"}) == (
        f"{log}: line 1, column 3 (collective_percent): two collective columns, 'coll' "
        "(column 2) and 'collective_percent': expected exactly one")


def test_cell_errors_of_a_mapped_column_use_the_files_names(tmp_path):
    log = tmp_path / "bad.csv"
    log.write_text("T_SEC,COLL_POS\n0,1\n0.01,abc\n")
    assert error_of(log, columns={"time": "T_SEC", "collective_percent": "COLL_POS"}) == (
        f"{log}: line 3, column 2 (coll_pos): non-numeric value 'abc'")
    log.write_text("T_SEC,COLL_POS\n0,1\n0.01,1\n0.005,1\n")
    assert error_of(log, columns={"time": "T_SEC", "collective_percent": "COLL_POS"}) == (
        f"{log}: line 4, column 1 (t_sec): time not increasing: 0.005 s comes after 0.01 s "
        "(line 3)")


def test_a_mapping_with_a_bag_is_refused(standard, tmp_path):
    path, _ = import_to_bag(standard[0], tmp_path / "bag")
    with pytest.raises(ParameterError, match="applies to logs"):
        read_collective(path, columns={"collective_percent": "X"})
    src = read_collective(path)
    lever = [m for m in standard[1][0] if m[0] == "/inceptor/collective"]
    assert len(src.messages) == len(lever) and len(src.airframe) == len(lever)
    # the bag's airframe messages are the log's, read back byte for byte
    assert src.airframe == [m[1] for m in standard[1][0] if m[0] == "/airframe/acceleration"]


# --------------------------------------------------------------------------- .mat errors

def _vars(n: int = 6) -> dict[str, np.ndarray]:
    return {"t": np.arange(n) * 0.01, "collective_percent": np.linspace(0.0, 1.0, n)}


@pytest.fixture(params=["v5", "v7.3"])
def save(request):
    """Write variables as a .mat of either version (the checks are the same code)."""
    def write(path: Path, variables: dict) -> Path:
        if request.param == "v5":
            return save_v5(path, variables, oned_as="column")
        return save_v73(path, variables)
    return write


def test_mat_nan(tmp_path, save):
    v = _vars()
    v["collective_percent"][2] = np.nan
    p = save(tmp_path / "nan.mat", v)
    assert error_of(p) == (f"{p}: variable 'collective_percent', element 3: non-finite value "
                           "nan (NaN/inf are not allowed)")


def test_mat_time_not_increasing(tmp_path, save):
    v = _vars()
    v["t"][[3, 4]] = v["t"][[4, 3]]
    p = save(tmp_path / "t.mat", v)
    assert error_of(p) == (f"{p}: variable 't', element 5: time not increasing: 0.03 s comes "
                           "after 0.04 s (element 4)")


def test_mat_duplicate_time_and_gap(tmp_path, save):
    v = _vars()
    v["t"][2] = v["t"][1]
    p = save(tmp_path / "dup.mat", v)
    assert error_of(p) == f"{p}: variable 't', element 3: duplicate time 0.01 s (same as element 2)"
    v = _vars()
    v["t"][4:] += 0.5
    p = save(tmp_path / "gap.mat", v)
    assert error_of(p) == (f"{p}: variable 't', element 5: gap of 0.51 s after 0.03 s "
                           "(element 4) exceeds the limit of 0.1 s (max_gap_s)")


def test_mat_wrong_lengths(tmp_path, save):
    v = _vars()
    v["collective_percent"] = v["collective_percent"][:4]
    p = save(tmp_path / "len.mat", v)
    assert error_of(p) == (f"{p}: variable 'collective_percent': has 4 elements, but the time "
                           "variable 't' has 6")


def test_mat_lever_out_of_range(tmp_path, save):
    v = {"t": _vars()["t"], "collective_deg": np.array([17.5, 50.0, 17.5, 17.5, 17.5, 17.5])}
    p = save(tmp_path / "range.mat", v)
    assert error_of(p) == (f"{p}: variable 'collective_deg', element 2: collective 50.0 deg is "
                           "50 deg above horizontal, outside the lever travel 0..35 deg (margin "
                           "2 deg): wrong unit?")


def test_mat_empty_and_single_sample(tmp_path, save):
    p = save(tmp_path / "empty.mat", {"t": np.zeros(0), "collective_percent": np.zeros(0)})
    assert error_of(p) == f"{p}: variable 't': is empty: no samples"
    p = save(tmp_path / "one.mat", _vars(1))
    assert error_of(p) == f"{p}: variable 't': only 1 sample: at least 2 samples are needed"


def test_mat_missing_and_unknown_variables(tmp_path, save):
    p = save(tmp_path / "miss.mat", {"t": _vars()["t"], "lever": _vars()["t"]})
    assert error_of(p) == (f"{p}: missing collective variable (expected one of "
                           "collective_percent, collective_deg, collective_rad); the file has "
                           "lever, t")
    p = save(tmp_path / "unit.mat", {"t": _vars()["t"], "collective": _vars()["t"]})
    assert error_of(p) == (f"{p}: variable 'collective': unknown collective variable "
                           "'collective' (expected exactly one of collective_percent, "
                           "collective_deg, collective_rad)")
    p = save(tmp_path / "map.mat", _vars())
    assert error_of(p, columns={"collective_percent": "COLL_POS"}) == (
        f"{p}: column mapping collective_percent=COLL_POS: no variable 'COLL_POS' in the file; "
        "the file has collective_percent, t")


def test_mat_matrix_is_not_a_vector(tmp_path):
    v = _vars()
    v["t"] = np.column_stack([v["t"], v["t"]])
    p = save_v5(tmp_path / "m.mat", v)
    assert error_of(p) == f"{p}: variable 't': is a 6x2 matrix, expected a vector (1xN or Nx1)"
    p = save_v5(tmp_path / "c.mat", {"t": "abc", "collective_percent": _vars()["t"]})
    assert error_of(p) == f"{p}: variable 't': is text (char), expected a numeric vector"


def test_not_a_mat_file(tmp_path):
    p = tmp_path / "x.mat"
    p.write_bytes(b"")
    assert error_of(p) == f"{p}: empty file: not a MATLAB .mat file"
    p.write_text("time,collective_percent\n0,0\n0.01,0\n" * 20)
    assert error_of(p).startswith(f"{p}: not a MATLAB .mat file (")
    assert error_of(tmp_path / "none.mat") == f"{tmp_path / 'none.mat'}: no such file"
    p73 = save_v73(tmp_path / "cut.mat", _vars(50))
    p73.write_bytes(p73.read_bytes()[:700])
    assert error_of(p73).startswith(f"{p73}: cannot read the v7.3 (HDF5) .mat file: ")


# --------------------------------------------------------------------------- the CLI

def test_cli_import_log_with_columns(tmp_path, standard, capsys):
    log = _other_csv(tmp_path / "other.csv")
    args = ["import-log", str(log), "-o", str(tmp_path / "bag"), "--column", "time=T_SEC",
            "--column", "collective_percent=COLL_POS", "--column", "airframe_z_m=heave"]
    assert arm_main(args) == 0
    assert "wrote" in capsys.readouterr().out
    from arm_rostools.bags import BagReader
    bag = BagReader(tmp_path / "bag")
    assert ([bytes(m.data) for m in bag.messages()] == [m[1] for m in standard[1][0]])


@pytest.mark.parametrize("options, message", [
    (["--column", "collective_percent"], "--column: column mapping 'collective_percent': "
     "expected FIELD=NAME, e.g. collective_percent=COLL_POS (fields: time, collective_percent, "
     "collective_deg, collective_rad, airframe_z_m)"),
    (["--column", "lever=COLL_POS"], "--column: column mapping lever=COLL_POS: unknown field "
     "'lever' (fields: time, collective_percent, collective_deg, collective_rad, "
     "airframe_z_m)"),
    (["--column", "time=A", "--column", "time=B"],
     "--column: column mapping: field time given twice (time=A and time=B)"),
    (["--column", "time=A", "--column", "collective_deg=a"],
     "--column: column mapping: fields time and collective_deg both name column 'a'"),
])
def test_cli_bad_columns_exit_2_in_one_line(tmp_path, capsys, options, message):
    out = tmp_path / "bag"
    assert arm_main(["import-log", str(SAMPLE), "-o", str(out), *options]) == 2
    assert capsys.readouterr().err == f"arm: error: {message}\n"
    assert not out.exists()


@pytest.mark.integration
def test_cli_bad_mat_exits_2_without_traceback(tmp_path):
    v = _vars()
    v["collective_percent"][2] = np.inf
    p = save_v73(tmp_path / "inf.mat", v)
    out = tmp_path / "bag"
    r = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "import-log", str(p), "-o",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr == (f"arm: error: {p}: variable 'collective_percent', element 3: "
                        "non-finite value inf (NaN/inf are not allowed)\n")
    assert not out.exists() and not (tmp_path / "bag.partial").exists()


@pytest.mark.integration
def test_cli_process_with_columns_equals_the_standard_csv(tmp_path, capsys):
    """arm process --column: every stage's messages as for the standard CSV (0.5 s log)."""
    from arm_rostools.bags import BagReader

    std = write_csv(tmp_path / "std.csv", STANDARD_HEADER, 50)
    other = _other_csv(tmp_path / "other.csv", 50)
    assert arm_main(["process", str(std), "-o", str(tmp_path / "a")]) == 0
    assert arm_main(["process", str(other), "-o", str(tmp_path / "b"), "--column", "time=T_SEC",
                     "--column", "collective_percent=COLL_POS", "--column",
                     "airframe_z_m=HEAVE"]) == 0
    capsys.readouterr()

    def by_topic(path: Path) -> dict[str, list[bytes]]:
        out: dict[str, list[bytes]] = {}
        for m in BagReader(path).messages():
            out.setdefault(m.topic, []).append(bytes(m.data))
        return out

    a, b = by_topic(tmp_path / "a"), by_topic(tmp_path / "b")
    assert len(a["/inceptor/collective"]) > 400 and "/arm/joint_states" in a
    # the stages' outputs are deterministic functions of the input bytes; /diagnostics may
    # carry timings, so it is compared by count only
    assert {t: v for t, v in a.items() if t != "/diagnostics"} == \
        {t: v for t, v in b.items() if t != "/diagnostics"}
    assert len(a.get("/diagnostics", [])) == len(b.get("/diagnostics", []))


def test_cli_missing_header_exits_2(tmp_path, capsys):
    log = _other_csv(tmp_path / "other.csv", 10)
    assert arm_main(["process", str(log), "-o", str(tmp_path / "run"), "--column",
                     "collective_percent=COLL"]) == 2
    line = len(sample_lines()[0]) + 1
    assert capsys.readouterr().err == (
        f"arm: error: {log}: line {line}: column mapping collective_percent=COLL: no column "
        "'COLL' in the file; the header has t_sec, pedal, coll_pos, heave\n")


# --------------------------------------------------------------------------- arm play

def test_play_source_of_a_mat_log_equals_the_csv(tmp_path, standard):
    p = save_v5(tmp_path / "run.mat", sample_arrays())
    mat = load_log_play_source(p, str(p), [], 1000.0)
    csv = load_log_play_source(standard[0], str(standard[0]), [], 1000.0)
    assert [(m.topic, m.data, m.log_time_ns) for m in mat.messages] == \
        [(m.topic, m.data, m.log_time_ns) for m in csv.messages]
    assert len(mat.messages) == len(standard[1][0])


def test_play_registers_mat_logs():
    from arm_rostools.play.source import source_loader

    assert source_loader("mat") is load_log_play_source
    assert source_loader("csv") is load_log_play_source
