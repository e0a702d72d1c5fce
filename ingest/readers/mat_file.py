"""MATLAB MAT-files: v4 to v7 through `scipy.io.loadmat`, v7.3 (HDF5) through h5py.

A series is located by a variable path (``ingest.mat_schema.MAT_VARIABLE``): a variable
name, then struct fields ``.field`` (of a 1x1 struct) and cells ``{N}`` (1-based, in MATLAB's
column-major order), and for a matrix ``(:,N)``, its N-th column (1-based), as
`ingest.mat_schema.mat_locator` writes it. A vector (1 x n or n x 1) is read whole.

A v7.3 file is HDF5 behind a 512-byte MATLAB header: every variable is a dataset (or, for a
struct, a group) whose ``MATLAB_class`` attribute names the MATLAB class, stored transposed
(MATLAB is column-major, HDF5 row-major: a MATLAB n x 3 matrix is a (3, n) dataset), and a cell
array is a dataset of object references into ``#refs#``.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import h5py
import numpy as np
import scipy.io
from scipy.io.matlab import MatReadError

from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen

T = TypeVar("T")

_LOCATOR = re.compile(r"(?P<variable>.+?)(?:\(:,(?P<column>[1-9][0-9]*)\))?")
_STEP = re.compile(r"\.(?P<field>[A-Za-z][A-Za-z0-9_]*)|\{(?P<cell>[1-9][0-9]*)\}")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_NUMERIC_CLASSES = frozenset(
    ("double", "single", "logical", "int8", "uint8", "int16", "uint16", "int32", "uint32",
     "int64", "uint64")
)  # fmt: skip
_SCIPY_CLASSES = {"float64": "double", "float32": "single", "bool": "logical"}
_DAMAGED = (OSError, KeyError, RuntimeError, AttributeError, TypeError, ValueError)
"""What h5py raises on damaged HDF5 data behind a sound header (read lazily, so late): its
own errors, or objects it cannot open (None links, names that are not text)."""


def read_mat(path: str | Path, columns: Sequence[str]) -> RawFile:
    """Read the series ``columns`` (variable paths) of a MAT-file; all must have one length.

    Raises
    ------
    DataFormatError
        Naming the file and the variable path: not a MAT-file, no such variable (the
        variables found are listed with their class and size), a field, cell or column that
        is not there, a matrix without a column number, values that are not numbers, or
        series of different lengths.
    """
    path_text = str(path)
    version, values = _read(
        path_text,
        columns,
        lambda mat: {column: frozen(_series(mat, column, path_text)) for column in columns},
    )
    first = columns[0] if columns else None
    other = next((c for c in columns if values[c].size != values[first].size), None)
    if other is not None:
        raise DataFormatError(
            path_text,
            f"has {values[other].size} values but '{first}' has {values[first].size}; the "
            "series of one sensor share its time base, so they must be of one length (give "
            "the other its own sensor)",
            field=other,
        )
    return RawFile(path=path_text, columns=values, meta={"mat_version": version})


def mat_variables(path: str | Path) -> list[str]:
    """The file's variables as ``NAME (class r x c)``, for messages and ``calib inspect``."""
    return _read(str(path), (), lambda mat: mat.listing())[1]


def _read(path: str, columns: Sequence[str], action: Callable[[Any], T]) -> tuple[str, T]:
    """``action`` on the opened file (v7.3 through h5py, else scipy; ``columns`` are what a v5
    file needs to load), with its version; a damaged file is a one-line DataFormatError."""
    mat = _V73File(path) if _is_hdf5(path) else _V5File(path, columns)
    try:
        return mat.version, action(mat)
    except DataFormatError:
        raise
    except _DAMAGED as error:
        raise DataFormatError(path, f"not a readable MAT-file: {error}") from None
    finally:
        mat.close()


def _is_hdf5(path: str) -> bool:
    try:
        return bool(h5py.is_hdf5(path))
    except OSError:
        return False


def _series(mat: _V5File | _V73File, locator: str, path: str) -> np.ndarray:
    """The float64 values at ``locator``: walk the variable path, then take the column."""
    match = _LOCATOR.fullmatch(locator)
    variable = match["variable"]
    name = _NAME.match(variable)
    if name is None:
        raise DataFormatError(path, "expected a MATLAB variable name", field=locator)
    node = mat.variable(name.group(), locator)
    walked = name.group()
    while len(walked) < len(variable):
        step = _STEP.match(variable, len(walked))
        if step is None:
            raise DataFormatError(
                path, f"expected .field or {{N}} after '{walked}' in the variable", field=locator
            )
        node = mat.step(node, walked, step, locator)
        walked += step.group()
    array = mat.numbers(node, walked, locator)
    return _column(array, walked, match["column"], path, locator)


def _column(array: np.ndarray, walked: str, column: str | None, path: str, locator: str):
    """A vector whole, or the N-th column of a matrix (MATLAB's own shape, 1-based N)."""
    size = "x".join(map(str, array.shape))
    if array.ndim != 2:
        raise DataFormatError(
            path, f"'{walked}' has {array.ndim} dimensions ({size}); expected a vector or a "
            "matrix", field=locator,
        )  # fmt: skip
    rows, cols = array.shape
    if column is None:
        if min(rows, cols) > 1:
            raise DataFormatError(
                path,
                f"'{walked}' is a {size} matrix; give position: N (1 to {cols}) for its N-th "
                "column",
                field=locator,
            )
        return array.reshape(-1)
    n = int(column)
    if rows == 1 and cols > 1:
        raise DataFormatError(
            path,
            f"'{walked}' is a row vector ({size}); remove position (it picks a matrix column)",
            field=locator,
        )
    if n > cols:
        raise DataFormatError(
            path, f"'{walked}' ({size}) has {cols} columns; position {n} is past them",
            field=locator,
        )  # fmt: skip
    return array[:, n - 1]


class _V5File:
    """A v4-v7 MAT-file, its needed variables loaded by scipy in MATLAB's shapes."""

    version = "5"

    def __init__(self, path: str, locators: Sequence[str]) -> None:
        self.path = path
        try:
            self.found = scipy.io.whosmat(path)
            names = [n for n in (_NAME.match(c) for c in locators) if n is not None]
            wanted = sorted({n.group() for n in names} & {name for name, _, _ in self.found})
            self.data = (
                scipy.io.loadmat(path, variable_names=wanted, squeeze_me=False) if wanted else {}
            )
        except NotImplementedError:  # scipy's answer to a v7.3 header
            raise DataFormatError(
                path, "not a readable MAT-file: a v7.3 header without readable HDF5 data"
            ) from None
        except (MatReadError, ValueError, TypeError, OSError, EOFError) as error:
            raise DataFormatError(path, f"not a readable MAT-file: {error}") from None
        if self.found:
            self.version = "4" if scipy.io.matlab.matfile_version(path)[0] == 0 else "5"

    def close(self) -> None:
        self.data = {}

    def listing(self) -> list[str]:
        return [f"{name} ({cls} {'x'.join(map(str, shape))})" for name, shape, cls in self.found]

    def variable(self, name: str, locator: str) -> object:
        if name not in self.data:
            raise _no_variable(self.path, name, self.listing(), locator)
        return self.data[name]

    def step(self, node: object, walked: str, step: re.Match, locator: str) -> object:
        if step["field"] is not None:
            names = getattr(getattr(node, "dtype", None), "names", None)
            if names is None:
                raise _not_a(self.path, walked, _describe_v5(node), "struct", locator)
            if node.size != 1:
                raise _struct_array(self.path, walked, node.shape, locator)
            if step["field"] not in names:
                raise _no_field(self.path, walked, step["field"], names, locator)
            return node[step["field"]].flat[0]
        if not (isinstance(node, np.ndarray) and node.dtype == object):
            raise _not_a(self.path, walked, _describe_v5(node), "cell array", locator)
        index = _cell_index(node.size, node.shape, walked, step, self.path, locator)
        return node.reshape(-1, order="F")[index]

    def numbers(self, node: object, walked: str, locator: str) -> np.ndarray:
        kind = getattr(getattr(node, "dtype", None), "kind", "")
        if not isinstance(node, np.ndarray) or kind not in "biuf" or node.dtype.names:
            raise _not_numbers(self.path, walked, _describe_v5(node), locator)
        return node.astype(np.float64, copy=False)


class _V73File:
    """A v7.3 MAT-file (HDF5), read lazily through h5py; arrays transposed to MATLAB's shape."""

    version = "7.3"

    def __init__(self, path: str) -> None:
        self.path = path
        try:
            self.file = h5py.File(path, "r")
        except OSError as error:
            raise DataFormatError(path, f"not a readable MAT-file (v7.3, HDF5): {error}") from None

    def close(self) -> None:
        self.file.close()

    def listing(self) -> list[str]:
        return [f"{name} ({_describe_h5(node)})" for name, node in self._variables().items()]

    def _variables(self) -> dict[str, h5py.Dataset | h5py.Group]:
        return {name: node for name, node in self.file.items() if not name.startswith("#")}

    def variable(self, name: str, locator: str) -> h5py.Dataset | h5py.Group:
        variables = self._variables()
        if name not in variables:
            raise _no_variable(self.path, name, self.listing(), locator)
        return variables[name]

    def step(self, node, walked: str, step: re.Match, locator: str):
        if step["field"] is not None:
            if not isinstance(node, h5py.Group) or _class(node) != "struct":
                raise _not_a(self.path, walked, _describe_h5(node), "struct", locator)
            if step["field"] not in node:
                raise _no_field(self.path, walked, step["field"], list(node), locator)
            field = node[step["field"]]
            if (
                isinstance(field, h5py.Dataset)
                and _class(field) != "cell"
                and field.dtype == h5py.ref_dtype
            ):
                raise _struct_array(self.path, walked, _shape(field), locator)
            return field
        if _class(node) != "cell":
            raise _not_a(self.path, walked, _describe_h5(node), "cell array", locator)
        shape = _shape(node)
        index = _cell_index(int(np.prod(shape)), shape, walked, step, self.path, locator)
        # HDF5's C order of the transposed array is MATLAB's column-major linear order
        return self.file[np.asarray(node[()]).reshape(-1)[index]]

    def numbers(self, node, walked: str, locator: str) -> np.ndarray:
        if (
            not isinstance(node, h5py.Dataset)
            or _class(node) not in _NUMERIC_CLASSES
            or node.dtype.names
        ):
            raise _not_numbers(self.path, walked, _describe_h5(node), locator)
        if node.attrs.get("MATLAB_empty", 0):
            return np.zeros((0, 0))
        return np.asarray(node[()], dtype=np.float64).T.reshape(_shape(node))


def _class(node: h5py.Dataset | h5py.Group) -> str:
    value = node.attrs.get("MATLAB_class", b"struct" if isinstance(node, h5py.Group) else b"")
    return value.decode() if isinstance(value, bytes) else str(value)


def _shape(node: h5py.Dataset | h5py.Group) -> tuple[int, ...]:
    """MATLAB's shape of a v7.3 dataset (HDF5 keeps it reversed); a 1-D dataset is a row."""
    if isinstance(node, h5py.Group):
        return (1, 1)
    if node.attrs.get("MATLAB_empty", 0):
        return (0, 0)
    shape = tuple(reversed(node.shape))
    return (1, *shape) if len(shape) == 1 else shape


def _describe_h5(node: h5py.Dataset | h5py.Group) -> str:
    if isinstance(node, h5py.Group):
        if "MATLAB_sparse" in node.attrs:
            return f"sparse {_class(node)} matrix"
        if _class(node) != "struct":
            return f"{_class(node)} object"
        return f"struct with fields {', '.join(node) or 'none'}"
    if node.dtype.names:  # complex numbers: a compound of real and imag
        return f"complex {_class(node)} {'x'.join(map(str, _shape(node)))}"
    return f"{_class(node) or node.dtype} {'x'.join(map(str, _shape(node)))}"


def _describe_v5(node: object) -> str:
    if not isinstance(node, np.ndarray):
        return type(node).__name__
    size = "x".join(map(str, node.shape))
    if node.dtype.names:
        return f"struct {size} with fields {', '.join(node.dtype.names)}"
    if node.dtype == object:
        return f"cell {size}"
    if node.dtype.kind == "U":
        return f"char {size}"
    name = str(node.dtype)
    return f"{_SCIPY_CLASSES.get(name, name)} {size}"


def _cell_index(
    count: int, shape: tuple[int, ...], walked: str, step: re.Match, path: str, locator: str
) -> int:
    """The 0-based linear index of cell ``{N}``, checked against the cell array's size."""
    index = int(step["cell"])
    if index > count:
        raise DataFormatError(
            path,
            f"'{walked}' is a cell {'x'.join(map(str, shape))}; {{{index}}} is past its "
            f"{count} cells",
            field=locator,
        )
    return index - 1


def _no_variable(path: str, name: str, listing: list[str], locator: str) -> DataFormatError:
    found = ", ".join(listing) or "none"
    return DataFormatError(path, f"no variable '{name}'; the file holds: {found}", field=locator)


def _no_field(path: str, walked: str, field: str, names, locator: str) -> DataFormatError:
    return DataFormatError(
        path,
        f"struct '{walked}' has no field '{field}'; its fields: {', '.join(names)}",
        field=locator,
    )


def _not_a(path: str, walked: str, found: str, expected: str, locator: str) -> DataFormatError:
    return DataFormatError(
        path, f"'{walked}' is a {found}, not a {expected}", field=locator
    )  # fmt: skip


def _struct_array(path: str, walked: str, shape, locator: str) -> DataFormatError:
    return DataFormatError(
        path,
        f"'{walked}' is a {'x'.join(map(str, shape))} struct array; expected a 1x1 struct",
        field=locator,
    )


def _not_numbers(path: str, walked: str, found: str, locator: str) -> DataFormatError:
    return DataFormatError(
        path,
        f"'{walked}' is a {found}; expected numbers (a vector, or a matrix with position: N)",
        field=locator,
    )
