"""Package discovery for setuptools (everything else is in pyproject.toml).

The design card fixes the top-level folders `diva/`, `tasks/`, `viz/` and `models/`; they
are installed as one namespace, `diva`, `diva.tasks`, `diva.viz` and `diva.models`.
pyproject.toml cannot find packages under such a mapping by itself, so they are found here:
every folder with an `__init__.py` below a root becomes a subpackage, and a new one
(e.g. `diva/study/`) is packaged without editing a list.
"""

from setuptools import find_packages, setup

ROOTS = {"diva": "diva", "diva.tasks": "tasks", "diva.viz": "viz", "diva.models": "models"}

packages = []
for name, folder in ROOTS.items():
    packages.append(name)
    packages += [f"{name}.{sub}" for sub in find_packages(folder)]

setup(packages=packages, package_dir=ROOTS)
