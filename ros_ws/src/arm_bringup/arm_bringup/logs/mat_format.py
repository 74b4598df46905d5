"""MATLAB ``.mat`` collective logs: v4/v5/v7 through ``scipy.io.loadmat``, v7.3 through h5py.

The thesis' pipeline was MATLAB, so its users have ``.mat`` files. A file's *variables* play
the part of a CSV's columns, with the same names (``t``/``time``/``time_s``,
``collective_percent``/``_deg``/``_rad``, ``airframe_z_m``, matched ignoring case) and the same
column mapping for other names. Variables are real numeric vectors (1xN or Nx1, any numeric
class); a file whose only variable is a scalar struct (``save('run.mat', 'log')``) is read as
that struct's fields. Everything unused is ignored, whatever its type.

This module only gets finite float vectors of one length out of the file and says where a
sample sits (``variable 't', element 5``, 1-based like MATLAB); the names are resolved by
:mod:`.columns` and the numbers checked by :mod:`.validation`, the code the CSV path uses. v7.3
files are HDF5: recognised by the HDF5 signature (at offset 0 or after MATLAB's 512-byte user
block), read with h5py, whose datasets hold MATLAB's column-major dims reversed. ROS-free.
Specified in ``docs/log_format.md`` ("MATLAB .mat logs").
"""

from __future__ import annotations

import hashlib
import io
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import LogFormatError, ParameterError
from .columns import check_columns, resolve_columns
from .validation import (
    DEFAULT_MAX_GAP_S,
    DEFAULT_RANGE_MARGIN_DEG,
    RawLog,
    SampleSite,
    build_raw_log,
    check_limits,
    read_file_bytes,
)

__all__ = ["MAT_SUFFIX", "read_mat_log"]

MAT_SUFFIX = ".mat"
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: MATLAB classes whose values are numbers (``logical`` and ``char`` are not lever samples).
_NUMERIC_CLASSES = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32",
                    "int64", "uint64"}


@dataclass(frozen=True)
class _Variable:
    """One candidate column: its name and either its values (a vector) or why it is none."""

    name: str
    values: np.ndarray | None
    problem: str = ""


def _dims(shape: tuple[int, ...]) -> str:
    """MATLAB's way of writing a size: ``3x2``."""
    return "x".join(str(d) for d in shape) if shape else "1x1"


def _numeric(name: str, array: np.ndarray, dims: tuple[int, ...]) -> _Variable:
    """A numeric array with MATLAB size ``dims`` -> a vector variable, or why it is not one."""
    if array.dtype.kind == "c":
        return _Variable(name, None, f"is complex ({_dims(dims)}), expected real numbers")
    if array.dtype.kind not in "iuf":
        return _Variable(name, None, f"is not numeric (dtype {array.dtype})")
    if len(dims) > 2 or (len(dims) == 2 and min(dims) > 1):
        return _Variable(name, None, f"is a {_dims(dims)} matrix, expected a vector "
                                     "(1xN or Nx1)")
    return _Variable(name, np.asarray(array, dtype=float).reshape(-1))


# --------------------------------------------------------------------------- v4 / v5 / v7

def _v5_variable(name: str, value: object) -> _Variable:
    """One variable (or struct field) as ``scipy.io.loadmat`` returns it."""
    if not isinstance(value, np.ndarray):  # sparse matrices, function handles, objects
        return _Variable(name, None, f"is a {type(value).__name__}, expected a numeric vector")
    if value.dtype.names is not None:
        return _Variable(name, None, f"is a {_dims(value.shape)} struct, expected a numeric "
                                     "vector")
    if value.dtype.kind == "O":
        return _Variable(name, None, f"is a {_dims(value.shape)} cell array, expected a "
                                     "numeric vector")
    if value.dtype.kind in "US":
        return _Variable(name, None, "is text (char), expected a numeric vector")
    return _numeric(name, value, value.shape)


def _v5_variables(name: str, data: bytes) -> tuple[list[_Variable], str, str]:
    """Variables, header text and format label of a v4/v5/v7 file."""
    from scipy.io import loadmat
    from scipy.io.matlab import matfile_version

    try:
        major, _ = matfile_version(io.BytesIO(data))
    except Exception as exc:  # noqa: BLE001 - scipy's failure modes on foreign bytes vary
        raise LogFormatError(name, f"not a MATLAB .mat file ({exc})") from None
    if major == 2:  # says v7.3, but no HDF5 signature where MATLAB puts it
        raise LogFormatError(name, "MATLAB v7.3 header, but no HDF5 data: truncated or "
                                   "corrupt .mat file")
    label = "MATLAB v4 .mat (scipy.io.loadmat)" if major == 0 else \
        "MATLAB v5/v7 .mat (scipy.io.loadmat)"
    try:
        content = loadmat(io.BytesIO(data), squeeze_me=False, struct_as_record=True,
                          chars_as_strings=True)
    except Exception as exc:  # noqa: BLE001 - a corrupt file fails anywhere in the parser
        raise LogFormatError(name, f"cannot read the .mat file: {type(exc).__name__}: "
                                   f"{exc}") from None
    header = content.get("__header__", b"")
    header_text = header.decode("latin-1", "replace") if isinstance(header, bytes) else ""
    items = [(k, v) for k, v in content.items() if not k.startswith("__")]
    if (len(items) == 1 and isinstance(items[0][1], np.ndarray)
            and items[0][1].dtype.names is not None and items[0][1].size == 1):
        struct = items[0][1].reshape(-1)[0]
        items = [(f, struct[f]) for f in struct.dtype.names]
    return [_v5_variable(k, v) for k, v in items], header_text.strip(), label


# --------------------------------------------------------------------------- v7.3 (HDF5)

def _is_hdf5(data: bytes) -> bool:
    """HDF5 signature at offset 0, 512, 1024, ... (MATLAB writes a 512-byte user block)."""
    offset = 0
    while offset + len(_HDF5_SIGNATURE) <= len(data):
        if data[offset:offset + len(_HDF5_SIGNATURE)] == _HDF5_SIGNATURE:
            return True
        offset = 512 if offset == 0 else offset * 2
    return False


def _attr_text(obj, key: str) -> str:
    value = obj.attrs.get(key)
    if value is None:
        return ""
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size else b""
    return value.decode("ascii", "replace") if isinstance(value, bytes) else str(value)


def _h5_variable(name: str, obj) -> _Variable:
    """One HDF5 dataset or group as MATLAB v7.3 writes a variable."""
    import h5py

    cls = _attr_text(obj, "MATLAB_class")
    if isinstance(obj, h5py.Group):
        return _Variable(name, None, f"is a {cls or 'group'}, expected a numeric vector")
    if obj.attrs.get("MATLAB_empty") is not None and int(np.asarray(
            obj.attrs["MATLAB_empty"]).reshape(-1)[0]):
        return _Variable(name, np.empty(0))  # MATLAB stores an empty array's dims as its data
    if cls == "char":
        return _Variable(name, None, "is text (char), expected a numeric vector")
    if cls == "logical":
        return _Variable(name, None, "is logical, expected a numeric vector")
    if cls == "cell" or obj.dtype.kind == "O":
        return _Variable(name, None, "is a cell array, expected a numeric vector")
    if cls and cls not in _NUMERIC_CLASSES:
        return _Variable(name, None, f"is of MATLAB class {cls}, expected a numeric vector")
    array = obj[()]
    dims = tuple(reversed(np.shape(array)))  # HDF5 holds MATLAB's column-major dims reversed
    if array.dtype.names is not None:
        kind = "complex" if set(array.dtype.names) == {"real", "imag"} else "compound"
        return _Variable(name, None, f"is {kind} ({_dims(dims)}), expected real numbers")
    return _numeric(name, np.asarray(array), dims)


def _h5_variables(name: str, data: bytes) -> tuple[list[_Variable], str, str]:
    """Variables, header text and format label of a v7.3 (HDF5) file."""
    try:
        import h5py
    except ImportError:  # pinned in requirements.txt; say how to do without it
        raise LogFormatError(name, "a MATLAB v7.3 (HDF5) .mat file needs h5py (pip install "
                                   "h5py), or re-save it in MATLAB with save(..., '-v7')"
                             ) from None
    header = data[:116].split(b"\x00", 1)[0].decode("latin-1", "replace").strip() \
        if data.startswith(b"MATLAB") else ""
    try:
        with h5py.File(io.BytesIO(data), "r") as f:
            keys = [k for k in f.keys() if not k.startswith("#")]  # #refs#, #subsystem#
            objs = [(k, f[k]) for k in keys]
            if (len(objs) == 1 and isinstance(objs[0][1], h5py.Group)
                    and _attr_text(objs[0][1], "MATLAB_class") in ("struct", "")):
                group = objs[0][1]
                objs = [(k, group[k]) for k in group.keys()]
            variables = [_h5_variable(k, o) for k, o in objs]
    except LogFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 - a corrupt HDF5 file fails anywhere in h5py
        raise LogFormatError(name, f"cannot read the v7.3 (HDF5) .mat file: "
                                   f"{type(exc).__name__}: {exc}") from None
    return variables, header, "MATLAB v7.3 .mat (HDF5, h5py)"


# --------------------------------------------------------------------------- reading

class _MatSite(SampleSite):
    """Errors located by variable name and 1-based element index (MATLAB's indexing)."""

    noun = "variable"

    def __init__(self, path: str, names: list[str]) -> None:
        super().__init__(path)
        self.names = names
        #: the used variables' values by name index, once read (for :meth:`text`)
        self.values: dict[int, np.ndarray] = {}

    def error(self, problem: str, index: int | None = None) -> LogFormatError:
        if index is None:
            return LogFormatError(self.path, problem)
        return LogFormatError(self.path, f"variable {self.names[index]!r}: {problem}")

    def missing_hint(self) -> str:
        # sorted: h5py lists a v7.3 file's variables alphabetically, scipy in file order
        return ("; the file has " + ", ".join(sorted(self.names, key=str.lower)) if self.names
                else "; the file has no variables")

    def sample_error(self, problem: str, c: int, k: int) -> LogFormatError:
        return LogFormatError(self.path, f"variable {self.names[c]!r}, element {k + 1}: "
                                         f"{problem}")

    def ref(self, k: int) -> str:
        return f"element {k + 1}"

    def text(self, c: int, k: int) -> str:
        return repr(float(self.values[c][k]))


def read_mat_log(path: str | Path, *, max_gap_s: float = DEFAULT_MAX_GAP_S,
                 range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG,
                 columns: Mapping[str, str] | None = None) -> RawLog:
    """Parse and validate a MATLAB ``.mat`` collective log (v4, v5, v7 or v7.3).

    The limits and ``columns`` (``{field: variable name}``) as for the CSV reader
    (:func:`arm_bringup.logs.csv_format.read_log`). Raises :class:`ParameterError` for bad
    limits and :class:`LogFormatError` (one line naming the file and, where it applies, the
    variable and the 1-based element) for the first problem found; check order:
    ``docs/log_format.md`` ("MATLAB .mat logs").
    """
    check_limits(max_gap_s, range_margin_deg)
    name = str(path)
    try:
        mapping = check_columns(columns)
    except ParameterError as exc:
        raise LogFormatError(name, str(exc)) from None
    data = read_file_bytes(path, "a MATLAB .mat log")
    if not data:
        raise LogFormatError(name, "empty file: not a MATLAB .mat file")
    reader = _h5_variables if _is_hdf5(data) else _v5_variables
    variables, header, label = reader(name, data)
    names = [v.name for v in variables]
    site = _MatSite(name, names)
    # Names that differ only in case are not refused here: unused ones are harmless, and two
    # that resolve to one field are "two time variables" etc. in resolve_columns.
    choice = resolve_columns(names, site, mapping)
    used = choice.used
    for c in used:
        if variables[c].values is None:
            raise site.error(variables[c].problem, c)
    values = [variables[c].values for c in used]
    n = len(values[0])
    for c, v in zip(used, values):
        if len(v) == 0:
            raise site.error("is empty: no samples", c)
    for c, v in zip(used[1:], values[1:]):
        if len(v) != n:
            raise site.error(f"has {len(v)} elements, but the time variable "
                             f"{names[choice.time]!r} has {n}", c)
    if n < 2:
        raise site.error("only 1 sample: at least 2 samples are needed", choice.time)
    for c, v in zip(used, values):
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise site.sample_error(f"non-finite value {float(v[bad[0]])!r} (NaN/inf are not "
                                    "allowed)", c, bad[0])
    site.values = dict(zip(used, values))
    return build_raw_log(site, names, choice, [v.copy() for v in values],
                         max_gap_s=max_gap_s, range_margin_deg=range_margin_deg,
                         comments=(header,) if header else (),
                         sha256=hashlib.sha256(data).hexdigest(), source_format=label)
