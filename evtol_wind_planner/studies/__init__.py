"""Studies: YAML specs of routes x modes x speed policies over a wind source, run serially, on local
processes or a Dask cluster, written as CSV/JSON tables and PNG figures; the paper's four case studies
(``config/studies/``) and ``reproduce``."""

from .spec import Route, SpecError, StudySpec, WindSource, load_spec, spec_from_mapping

__all__ = ["Route", "SpecError", "StudySpec", "WindSource", "load_spec", "spec_from_mapping", "run_study",
           "read_rows"]


def __getattr__(name):  # lazy: the runner pulls in tqdm and the planner
    if name in ("run_study", "read_rows"):
        from . import runner
        return getattr(runner, name)
    raise AttributeError(name)
