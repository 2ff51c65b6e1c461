"""The one exception type diva raises on purpose for bad input.

Everything that validates input (configs, `diva.tasks.load`, estimators' `fit`, CLI
parsers, paths and databases) raises `InvalidInputError` with the offending value and what
was expected. It is a `ValueError`, so callers may catch either; the CLI catches only this
type (one line, exit 2), so that a real bug keeps its traceback.
"""


class InvalidInputError(ValueError):
    """Bad input: a value out of range, an unknown name, an unusable path."""


class InvalidInputTypeError(InvalidInputError, TypeError):
    """Bad input of the wrong type (also a `TypeError`)."""
