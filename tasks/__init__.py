"""dm_control domains of diva-rl and their registry, mirroring `dm_control.suite.load`."""

from diva.errors import InvalidInputError
from diva.tasks import bicycle, hill_car

_DOMAINS = {"hill_car": hill_car, "bicycle": bicycle}

ALL_TASKS = tuple(
    (domain_name, task_name)
    for domain_name, domain in _DOMAINS.items()
    for task_name in domain.SUITE
)


def load(domain, task, task_kwargs=None, environment_kwargs=None):
    """Returns the dm_control `Environment` of `domain`/`task`, like `dm_control.suite.load`.

    Args:
      domain: a domain name, e.g. ``"hill_car"``.
      task: a task of that domain, e.g. ``"reach_top"``.
      task_kwargs: keyword arguments of the task factory (e.g. ``{"friction": 0.01,
        "random": 0}``).
      environment_kwargs: keyword arguments of `control.Environment`.

    Raises:
      ValueError: for an unknown domain or task (naming the valid ones), or a task
        parameter out of its range.
    """
    if domain not in _DOMAINS:
        raise InvalidInputError(f"unknown domain {domain!r}; valid domains: {sorted(_DOMAINS)}")
    suite = _DOMAINS[domain].SUITE
    if task not in suite:
        raise InvalidInputError(
            f"unknown task {task!r} of domain {domain!r}; valid tasks: {sorted(suite)}")
    task_kwargs = dict(task_kwargs or {})
    if environment_kwargs is not None:
        task_kwargs["environment_kwargs"] = environment_kwargs
    try:
        return suite[task](**task_kwargs)
    except TypeError as error:
        if "unexpected keyword argument" in str(error):
            raise InvalidInputError(f"{domain}/{task}: {error}") from None
        raise
