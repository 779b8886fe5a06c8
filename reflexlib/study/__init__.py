"""The study: its conditions as data (:mod:`~reflexlib.study.conditions`, the config → Setup,
chains, modulator families), where notebooks find the repository (:mod:`~reflexlib.study.paths`),
a run's manifest (:mod:`~reflexlib.study.provenance`) and a fresh clone's file dates
(:mod:`~reflexlib.study.checkout`). The names below are the package's API
(``reflexlib.study.condition``)."""
from .conditions import (CONFIG_SCHEMA, FAMILIES, PAPER_STARTS, REPLACED_JSON, Condition, ReplacedChain,
                         body_from_config, check_config, check_replaced, condition, config_errors, families,
                         format_A, load_condition, load_config, read_replaced, replaced_path,
                         start_of, validate_config)

__all__ = ["Condition", "ReplacedChain", "condition", "body_from_config", "families", "format_A",
           "check_config", "config_errors", "CONFIG_SCHEMA", "load_config", "validate_config",
           "FAMILIES", "PAPER_STARTS", "REPLACED_JSON", "check_replaced", "load_condition", "read_replaced",
           "replaced_path", "start_of"]
