"""MJCF models of diva-rl, shipped as package data (read with `importlib.resources`)."""

from importlib import resources


def read(name: str) -> str:
    """Returns the text of the MJCF file `name` (e.g. ``"hill_car.xml"``)."""
    path = resources.files(__name__).joinpath(name)
    if not path.is_file():
        raise FileNotFoundError(f"no model {name!r} in diva.models")
    return path.read_text()
