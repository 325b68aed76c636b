"""An input file of ``simulate --input-file``: CSV, header ``t,<input names...>``,
one row per time, read into an :class:`~generator.analysis.inputs.InputTable`.

Rows are numbered as the file's lines (the header is row 1); blank lines
are skipped.  Every error names the file, the row and the column: a header
that does not start with ``t``, an unknown or repeated input column, a row
with too few or too many fields, text, NaN or an infinity, a time before
the previous row's or one given three times.
"""
import csv
import os

from ..core.errors import DomainError, FlexgenError, UnknownNameError, ValueTypeError
from .inputs import MAX_ROWS, InputTable

#: Largest input file read (bytes).
MAX_BYTES = 512 * 2**20


class InputFileError(FlexgenError, OSError):
    """The input file cannot be read (missing, a directory, no permission)."""


def read_input_file(path, input_names, where, hold="linear"):
    """The :class:`InputTable` of the CSV file ``path`` for a model with
    inputs ``input_names`` (``where``: the model's name, for messages)."""
    name = os.fspath(path)
    try:
        size = os.path.getsize(name)
        if size > MAX_BYTES:
            raise DomainError(f"input file {name}: {size / 2**20:.0f} MiB, at most {MAX_BYTES / 2**20:.0f} MiB")
        with open(name, newline="", encoding="utf-8") as f:
            lines = list(enumerate(csv.reader(f), start=1))
    except UnicodeDecodeError:
        raise ValueTypeError(f"input file {name} is not UTF-8 text (a CSV file is needed)") from None
    except csv.Error as exc:
        raise ValueTypeError(f"input file {name} is not valid CSV: {exc}") from None
    except OSError as exc:
        raise InputFileError(f"cannot read the input file {name}: {exc.strerror or exc}") from None
    lines = [(k, [c.strip() for c in row]) for k, row in lines if row and any(c.strip() for c in row)]
    if not lines:
        raise ValueTypeError(f"input file {name} is empty (a header t,<input names...> and rows are needed)")
    head_row, head = lines[0]
    if head[0] != "t":
        raise ValueTypeError(f"input file {name}, row {head_row}, column 1: the header must start with 't' "
                             f"(then input names of {where}: {', '.join(input_names)}), got {head[0]!r}")
    cols = head[1:]
    for k, c in enumerate(cols, start=2):
        if c not in input_names:
            raise UnknownNameError("input", c, input_names,
                                   f"{where} (input file {name}, row {head_row}, column {k})")
        if c in cols[:k - 2]:
            raise ValueTypeError(f"input file {name}, row {head_row}, column {k}: input {c!r} appears twice")
    if not cols:
        raise ValueTypeError(f"input file {name}, row {head_row}: no input columns after 't'")
    body = lines[1:]
    if not body:
        raise ValueTypeError(f"input file {name} has a header but no rows")
    if len(body) > MAX_ROWS:
        raise DomainError(f"input file {name} has {len(body):,} rows, at most {MAX_ROWS:,} allowed")
    t, values, rows = [], [], []
    for row, cells in body:
        if len(cells) != len(head):
            raise ValueTypeError(f"input file {name}, row {row}: {len(cells)} fields, the header has "
                                 f"{len(head)} ({', '.join(head)})")
        nums = [_number(c, name, row, k + 1, head[k]) for k, c in enumerate(cells)]
        t.append(nums[0])
        values.append(nums[1:])
        rows.append(row)
    return InputTable(t, values, cols, hold=hold, source=f"input file {name}", rows=rows)


def _number(text, name, row, col, head):
    try:
        v = float(text)
    except ValueError:
        raise ValueTypeError(f"input file {name}, row {row}, column {col} ({head!r}): {text!r} is not a "
                             "number") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise DomainError(f"input file {name}, row {row}, column {col} ({head!r}): {text!r} is not finite; "
                          "every entry must be a finite number")
    return v
