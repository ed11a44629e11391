"""Reading and writing linear models as ``.npz`` and MATLAB ``.mat`` files.

A file holds one model (arrays ``A, B, C, D``) or a family of models stacked along a first axis
(``A`` of shape ``(L, n, n)`` ...), with optional ``state_names``, ``input_names``,
``output_names`` (string arrays, or MATLAB cell arrays of strings) and ``names`` (one label per
model). This is how linearisations exported from other tools (MATLAB, PSAT, PowerFactory via
scripts) come in.

A file written by another tool names its arrays its own way (PST's ``svm_mgen``: ``a_mat``,
``b_vr``, ``c_spd``...). ``variables`` maps each of ``A, B, C, D`` (and the name lists) onto a
variable of the file with an optional index expression in Python's 0-based notation:
``a_mat``, ``b_vr[:, 8]`` (column 8, kept as a column), ``c_spd[8, :]`` (row 8, kept as a
row), ``c_p[[0, 3], :]``, ``b[:, 2:4]``; a scalar index keeps its axis (length 1), as MATLAB's
``b_vr(:, 9)`` does. The expression is parsed, never evaluated. ``state_names``,
``input_names``, ``output_names`` may also be given as lists of names.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import scipy.io

from .errors import ConfigurationError
from .types import LinearModel


def _problem(path: Path, message: str, field: str = "") -> ConfigurationError:
    return ConfigurationError([(str(path), None, field, message)])


#: The keys a ``variables`` mapping may set.
MAPPABLE = ("A", "B", "C", "D", "state_names", "input_names", "output_names", "names")

_EXPRESSION = re.compile(r"^\s*([A-Za-z_]\w*)\s*(?:\[(.*)\])?\s*$", re.DOTALL)
_INTEGER = re.compile(r"^[+-]?\d+$")


def _split_top(text: str) -> list[str]:
    """``text`` split at the commas outside square brackets."""
    parts, depth, current = [], 0, []
    for char in text:
        if char == "[":
            depth += 1
        elif char == "]":
            depth -= 1
            if depth < 0:
                raise ValueError("unbalanced ']'")
        if char == "," and depth == 0:
            parts.append("".join(current))
            current = []
        else:
            current.append(char)
    if depth:
        raise ValueError("unbalanced '['")
    parts.append("".join(current))
    return [p.strip() for p in parts]


def _integer(text: str, what: str) -> int:
    if not _INTEGER.match(text):
        raise ValueError(f"{what} {text!r} is not an integer")
    return int(text)


def _index_item(text: str):
    """One axis of an index expression: ``:``, ``a:b[:c]``, ``i`` (kept as length 1) or a
    list ``[i, j, ...]``."""
    if not text:
        raise ValueError("an empty index (write ':' for a whole axis)")
    if text.startswith("["):
        if not text.endswith("]"):
            raise ValueError(f"list index {text!r} must end with ']'")
        items = [t for t in _split_top(text[1:-1])]
        if not items or any(not t for t in items):
            raise ValueError(f"list index {text!r} must hold integers separated by commas")
        return [_integer(t, "list entry") for t in items]
    if ":" in text:
        bounds = text.split(":")
        if len(bounds) > 3:
            raise ValueError(f"slice {text!r} has more than two ':'")
        values = [None if not b.strip() else _integer(b.strip(), "slice bound")
                  for b in bounds]
        if len(values) == 3 and values[2] == 0:
            raise ValueError(f"slice {text!r} has step 0")
        return slice(*values)
    i = _integer(text, "index")
    return slice(i, i + 1 if i != -1 else None)


def parse_variable(expression: str) -> tuple[str, tuple]:
    """``(variable, index)`` of an expression such as ``b_vr[:, 8]`` (module docstring):
    ``index`` is a tuple of slices and integer lists for :func:`select`. Raises
    ``ValueError`` with what is wrong; nothing is evaluated."""
    match = _EXPRESSION.match(expression)
    if not match:
        raise ValueError(f"{expression!r} is not a variable name with an optional index "
                         "such as b_vr[:, 8]")
    name, index = match.group(1), match.group(2)
    if index is None:
        return name, ()
    return name, tuple(_index_item(item) for item in _split_top(index))


def select(array: np.ndarray, index: tuple, expression: str) -> np.ndarray:
    """``array`` indexed axis by axis (every axis kept), with a ``ValueError`` naming the axis
    when an index is out of range or the expression has more axes than the array."""
    array = np.asarray(array)
    if len(index) > array.ndim:
        raise ValueError(f"{expression!r} indexes {len(index)} axes of an array of shape "
                         f"{array.shape}")
    for axis, item in enumerate(index):
        size = array.shape[axis]
        if isinstance(item, list):
            bad = [i for i in item if not -size <= i < size]
            if bad:
                raise ValueError(f"{expression!r}: index {bad[0]} is out of range for axis "
                                 f"{axis} of shape {array.shape} (0-based)")
            array = np.take(array, item, axis=axis)
        else:
            start = item.start
            if item.stop is not None and item.stop - (start or 0) == 1 and item.step is None \
                    and start is not None and not -size <= start < size:
                raise ValueError(f"{expression!r}: index {start} is out of range for axis "
                                 f"{axis} of shape {array.shape} (0-based)")
            key = [slice(None)] * array.ndim
            key[axis] = item
            array = array[tuple(key)]
            if array.shape[axis] == 0:
                raise ValueError(f"{expression!r} selects nothing on axis {axis} of shape "
                                 f"{array.shape}")
    return array


def _mapped(arrays: dict, variables: dict, path: Path) -> dict:
    """The file's arrays under the keys of ``variables`` (expressions or name lists)."""
    out = {}
    for key, expression in variables.items():
        field = f"variables.{key}"
        if key not in MAPPABLE:
            raise _problem(path, f"unknown key {key!r}; a mapping sets {list(MAPPABLE)}", field)
        if isinstance(expression, (list, tuple)):
            out[key] = np.array([str(e) for e in expression], dtype=object)
            continue
        try:
            name, index = parse_variable(str(expression))
        except ValueError as exc:
            raise _problem(path, f"bad index expression: {exc}", field) from None
        if name not in arrays:
            raise _problem(path, f"no variable {name!r} in the file (it holds "
                           f"{sorted(arrays)})", field)
        try:
            out[key] = select(arrays[name], index, str(expression))
        except ValueError as exc:
            raise _problem(path, str(exc), field) from None
    return out


def _strings(value, path: Path, key: str):
    if value is None:
        return None
    array = np.asarray(value, dtype=object).ravel()
    out = []
    for item in array:
        while isinstance(item, np.ndarray):  # MATLAB cells arrive nested
            item = item.ravel()[0] if item.size else ""
        if isinstance(item, bytes):
            item = item.decode("utf-8", "replace")
        if not isinstance(item, (str, np.str_)):
            raise _problem(path, f"{key} must hold text, found {type(item).__name__} values")
        out.append(str(item).strip())
    return tuple(out)


def _read_arrays(path: Path) -> dict:
    suffix = path.suffix.lower()
    if suffix not in (".npz", ".mat"):
        raise _problem(path, "model files must end in .npz or .mat")
    try:
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                if not hasattr(data, "files"):
                    raise ValueError("not an .npz archive (a single .npy array?)")
                return {key: data[key] for key in data.files}
        data = scipy.io.loadmat(path, squeeze_me=False, chars_as_strings=True)
        return {k: v for k, v in data.items() if not k.startswith("__")}
    except ConfigurationError:
        raise
    except OSError as exc:
        raise _problem(path, f"cannot read model file: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - numpy, zipfile and scipy each raise their own
        # (EOFError for a 0-byte file, BadZipFile, MatReadError, pickled object arrays...)
        raise _problem(path, f"cannot read model file: {type(exc).__name__}: {exc}") from None


def _real_array(arrays: dict, key: str, path: Path) -> np.ndarray | None:
    """``arrays[key]`` as a finite real float array, or a :class:`ConfigurationError`."""
    if key not in arrays:
        return None
    value = np.asarray(arrays[key])
    if value.dtype.kind == "c":
        raise _problem(path, f"{key} is complex ({value.dtype}); model matrices must be real")
    if value.dtype.kind not in "fiub":
        raise _problem(path, f"{key} must be a numeric array, found dtype {value.dtype}")
    value = value.astype(float)
    if not np.all(np.isfinite(value)):
        raise _problem(path, f"{key} has non-finite entries (inf or NaN)")
    return value


def _stack(A, B, C, D, path: Path):
    """Per-model ``(A, B, C, D)``, after checking every shape against ``A``'s."""
    if A.ndim not in (2, 3):
        raise _problem(path, f"A must be (n, n) or a stack (L, n, n), found shape {A.shape}")
    stacked = A.ndim == 3
    n = A.shape[-1]
    if A.shape[-2] != n:
        raise _problem(path, f"A must be square, found shape {A.shape}")
    count = A.shape[0] if stacked else 1
    if stacked and count == 0:
        raise _problem(path, "the stack holds no model (A has shape (0, n, n))")
    arrays = {"A": A, "B": B, "C": C} | ({} if D is None else {"D": D})
    for key, value in arrays.items():
        if value.ndim != A.ndim:
            raise _problem(path, f"{key} has {value.ndim} dimensions, A has {A.ndim}: give "
                           f"every matrix as one model (2 axes) or every one as a stack of "
                           f"the same length (3 axes)")
        if stacked and value.shape[0] != count:
            raise _problem(path, f"stacks of different lengths: A holds {count} models, "
                           f"{key} holds {value.shape[0]}")
    m, p = B.shape[-1], C.shape[-2]
    expected = {"B": (n, m), "C": (p, n), "D": (p, m)}
    for key, shape in expected.items():
        if key in arrays and arrays[key].shape[-2:] != shape:
            raise _problem(path, f"{key} has shape {arrays[key].shape[-2:]} per model; with "
                           f"{n} states (A), {m} inputs (B) and {p} outputs (C) it must be "
                           f"{shape}")
    if not stacked:
        return [(A, B, C, D)]
    return [(A[k], B[k], C[k], None if D is None else D[k]) for k in range(count)]


def read_models(path: str | Path, variables: dict | None = None) -> tuple[LinearModel, ...]:
    """Read every model of a file (see the module docstring for the layout).

    ``variables`` maps ``A, B, C, D`` and the name lists onto the file's own variables with
    optional index expressions (module docstring); unmapped keys are read under their own
    names. ``D`` defaults to zero.

    Raises
    ------
    ConfigurationError
        Naming the file: missing or unreadable file, missing ``A``/``B``/``C``, complex or
        non-numeric or non-finite entries, inconsistent shapes or stack lengths, name lists of
        the wrong length.
    """
    path = Path(path)
    arrays = _read_arrays(path)
    if variables:
        arrays = {**{k: v for k, v in arrays.items() if k in MAPPABLE and k not in variables},
                  **_mapped(arrays, dict(variables), path)}
    missing = [key for key in ("A", "B", "C") if key not in arrays]
    if missing:
        raise _problem(path, f"missing arrays {missing}; found {sorted(arrays)}"
                       + ("; map them with 'variables' (e.g. A: a_mat)" if not variables
                          else ""))
    A, B, C, D = (_real_array(arrays, key, path) for key in ("A", "B", "C", "D"))
    per_model = _stack(A, B, C, D, path)
    n, m, p = A.shape[-1], B.shape[-1], C.shape[-2]
    names = {}
    for key, size in (("state_names", n), ("input_names", m), ("output_names", p),
                      ("names", len(per_model))):
        names[key] = _strings(arrays.get(key), path, key)
        if names[key] is not None and len(names[key]) != size:
            raise _problem(path, f"{key} holds {len(names[key])} names for {size} "
                           f"{'models' if key == 'names' else key.split('_')[0] + 's'}")
        if names[key] is not None and len(set(names[key])) != len(names[key]):
            raise _problem(path, f"{key} repeats a name: {list(names[key])}")
    stacked = A.ndim == 3
    labels = names["names"] or tuple(
        f"{path.stem}-{k + 1}" if stacked else path.stem for k in range(len(per_model)))
    models = []
    for k, (a, b, c, d) in enumerate(per_model):
        try:
            models.append(LinearModel(a, b, c, d, state_names=names["state_names"],
                                      input_names=names["input_names"],
                                      output_names=names["output_names"], name=labels[k]))
        except ValueError as exc:
            raise _problem(path, f"model {k + 1}: {exc}") from None
    return tuple(models)


def write_model(model: LinearModel, path: str | Path, notes=None) -> Path:
    """Write one model as ``.npz`` or ``.mat`` (chosen by the suffix), names included;
    ``notes`` (a mapping of name -> text) are stored as further string entries (e.g. the
    feedback sign of a controller), ignored by :func:`read_models`."""
    path = Path(path)
    arrays = {"A": model.A, "B": model.B, "C": model.C, "D": model.D,
              "state_names": np.array(model.state_names, dtype=str),
              "input_names": np.array(model.input_names, dtype=str),
              "output_names": np.array(model.output_names, dtype=str),
              **{key: np.array(str(text)) for key, text in (notes or {}).items()}}
    if path.suffix.lower() == ".npz":
        np.savez(path, **arrays)
    elif path.suffix.lower() == ".mat":
        arrays = {k: (np.array(list(v), dtype=object) if v.dtype.kind == "U" and v.ndim else v)
                  for k, v in arrays.items()}
        scipy.io.savemat(path, arrays)
    else:
        raise ValueError("model files must end in .npz or .mat")
    return path


def read_controller_file(path: str | Path, input_name: str, output_name: str) -> LinearModel:
    """Read a single-model file as a controller, naming its input and output when the file
    does not (a controller exported by another tool usually carries no signal names)."""
    models = read_models(path)
    if len(models) != 1:
        raise _problem(Path(path), f"a controller file holds one model, found {len(models)}")
    model = models[0]
    if model.n_inputs != 1 or model.n_outputs != 1:
        return model
    names = {}
    if model.input_names == ("u0",):
        names["input_names"] = (input_name,)
    if model.output_names == ("y0",):
        names["output_names"] = (output_name,)
    return model.replace(**names) if names else model


def check_controller_signals(controller: LinearModel, path: str | Path,
                             plant_outputs, plant_inputs) -> None:
    """A controller read from ``path`` reads plant outputs and drives plant inputs: every one of
    its signal names must be the plant's (a :class:`ConfigurationError` naming the file)."""
    for what, names, available in (("inputs", controller.input_names, plant_outputs),
                                   ("outputs", controller.output_names, plant_inputs)):
        unknown = [name for name in names if name not in available]
        if unknown:
            side = "outputs" if what == "inputs" else "inputs"
            raise _problem(Path(path), f"controller {what} {unknown} are not plant {side} "
                           f"(the plant's {side}: {list(available)})")
