"""RunSpec: everything one ``navbench train`` invocation does, validated by pydantic.

A spec has five sections -- ``env``, ``algo``, ``train``, ``eval``, ``tracking`` -- loaded from a
YAML or TOML file, then changed by ``--set section.field=value`` overrides and the CLI's
shortcut flags. Unknown keys are refused; every field is typed, bounded and described
(``navbench spec schema`` writes the JSON schema). Errors come back as one line per bad field,
``section.field: what is wrong``.

This module imports neither torch nor mlflow.
"""

from navbench.spec.algo import AlgoSection
from navbench.spec.loading import (
    SpecError,
    apply_overrides,
    build_spec,
    format_validation_error,
    load_spec,
    parse_float_list,
    parse_int_list,
    parse_obstacles,
    parse_set,
    read_spec_file,
)
from navbench.spec.run_spec import RUNTIME_FIELDS, RunSpec, spec_json_schema
from navbench.spec.sections import (
    DEFAULT_EXPERIMENT,
    DEFAULT_RUNS_DIR,
    EnvSection,
    EvalSection,
    RewardSection,
    TrackingSection,
    TrainSection,
)

__all__ = [
    "DEFAULT_EXPERIMENT",
    "DEFAULT_RUNS_DIR",
    "RUNTIME_FIELDS",
    "AlgoSection",
    "EnvSection",
    "EvalSection",
    "RewardSection",
    "RunSpec",
    "SpecError",
    "TrackingSection",
    "TrainSection",
    "apply_overrides",
    "build_spec",
    "format_validation_error",
    "load_spec",
    "parse_float_list",
    "parse_int_list",
    "parse_obstacles",
    "parse_set",
    "read_spec_file",
    "spec_json_schema",
]
