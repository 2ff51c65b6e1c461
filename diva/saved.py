"""Reading saved utilities (``.npz``) safely: one error type for every malformed file.

`read_npz` checks, before any array is decompressed, that the file is a zip of exactly
the expected ``.npy`` members whose uncompressed sizes stay under `MAX_BYTES` (a zip bomb
is refused by its declared sizes), then loads with ``allow_pickle=False`` and checks every
array's dimensions, dtype kind and finiteness. The rankers' `load` methods add the checks
that tie the arrays together (shapes that agree, valid parameters).
"""

import json
import math
import zipfile
from pathlib import Path

import numpy as np

from diva.errors import InvalidInputError

MAX_BYTES = 512 * 2**20  # uncompressed: far above any utility fitted on this machine


class SavedUtilityError(InvalidInputError):
    """A saved utility file that cannot be read back as a valid fitted utility."""


# (ndim, dtype kinds) per member: "f" float, "i" integer, "U" unicode text.
Spec = dict[str, tuple[int, str]]


def read_npz(path, spec: Spec, what: str) -> dict[str, np.ndarray]:
    """The arrays of the ``.npz`` file `path`, checked against `spec`; raises
    `SavedUtilityError` naming `what` and the first problem."""
    path = Path(path)
    if not path.is_file():
        raise SavedUtilityError(f"{what} file {str(path)!r} does not exist or is not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            members = {info.filename: info.file_size for info in archive.infolist()}
    except (zipfile.BadZipFile, OSError) as error:
        raise SavedUtilityError(f"{what} file {str(path)!r} is not an .npz archive "
                                f"({error})") from None
    expected = {f"{name}.npy" for name in spec}
    if set(members) != expected:
        raise SavedUtilityError(f"{what} file {str(path)!r} holds {sorted(members)}, expected "
                                f"{sorted(expected)}")
    total = sum(members.values())
    if total > MAX_BYTES:
        raise SavedUtilityError(f"{what} file {str(path)!r} would decompress to {total:,} "
                                f"bytes, more than the {MAX_BYTES:,} allowed")
    arrays = {}
    try:
        _check_members(path, what)
        with np.load(path, allow_pickle=False) as data:
            for name, (ndim, kinds) in spec.items():
                array = data[name]
                if array.ndim != ndim or array.dtype.kind not in kinds:
                    raise SavedUtilityError(
                        f"{what} file {str(path)!r}: {name} is a {array.ndim}-D {array.dtype} "
                        f"array, expected {ndim}-D of kind {kinds!r}")
                if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
                    raise SavedUtilityError(
                        f"{what} file {str(path)!r}: {name} holds NaN or infinite values")
                arrays[name] = array
    except SavedUtilityError:
        raise
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, RuntimeError,
            NotImplementedError, MemoryError) as error:
        raise SavedUtilityError(f"{what} file {str(path)!r} cannot be read "
                                f"({type(error).__name__}: {error})") from None
    return arrays


def _check_members(path: Path, what: str) -> None:
    """Each member plainly stored or deflated, not encrypted, its ``.npy`` header a plain
    dtype whose declared shape fits the bytes the member holds (read before any array)."""
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            where = f"{what} file {str(path)!r}: {info.filename}"
            if info.flag_bits & 0x1:
                raise SavedUtilityError(f"{where} is encrypted")
            if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                raise SavedUtilityError(f"{where} uses compression method "
                                        f"{info.compress_type}, not stored or deflated")
            with archive.open(info) as member:
                version = np.lib.format.read_magic(member)
                header = (np.lib.format.read_array_header_1_0 if version == (1, 0) else
                          np.lib.format.read_array_header_2_0)
                shape, _, dtype = header(member, max_header_size=10_000)
                data_bytes = info.file_size - member.tell()
            if dtype.hasobject:
                raise SavedUtilityError(f"{where} holds Python objects")
            declared = math.prod(shape) * dtype.itemsize
            if declared != data_bytes:
                raise SavedUtilityError(f"{where} declares shape {shape} ({declared:,} bytes) "
                                        f"but holds {data_bytes:,}")


def read_params(text: np.ndarray, factory, what: str):
    """The estimator ``factory(**params)`` from the JSON parameters saved in `text`,
    its parameters checked (``_check_params``)."""
    try:
        params = json.loads(str(text))
        if not isinstance(params, dict):
            raise ValueError("not a JSON object")
        estimator = factory(**params)
        estimator._check_params()
    except InvalidInputError as error:
        raise SavedUtilityError(f"{what}: bad saved parameters: {error}") from None
    except (ValueError, TypeError, RecursionError) as error:
        raise SavedUtilityError(f"{what}: unreadable saved parameters "
                                f"({type(error).__name__}: {str(error)[:80]})") from None
    return estimator


def check_count(what: str, name: str, value, minimum: int, maximum: int) -> int:
    """A saved count (a 0-d integer array) as an int in [minimum, maximum]."""
    value = int(value)
    if not minimum <= value <= maximum:
        raise SavedUtilityError(f"{what}: {name} is {value:,}, expected {minimum:,} .. "
                                f"{maximum:,}")
    return value


def check_positive(what: str, name: str, array: np.ndarray) -> None:
    """Every entry of a saved array > 0 (a scale factor, say)."""
    if not np.all(array > 0):
        raise SavedUtilityError(f"{what}: {name} holds values <= 0")


def check_shapes(what: str, **shapes) -> None:
    """Raises `SavedUtilityError` unless each named array's shape matches
    ``(actual, expected)``."""
    for name, (actual, expected) in shapes.items():
        if tuple(actual) != tuple(expected):
            raise SavedUtilityError(f"{what}: {name} has shape {tuple(actual)}, expected "
                                    f"{tuple(expected)}")
