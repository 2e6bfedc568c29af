"""The library tests' config (read with PyYAML, the schema's defaults filled by conftest) is the one Snakemake reads."""

from __future__ import annotations

import copy

import yaml

from conftest import ROOT, load_config


def test_the_tests_config_is_snakemakes_validated_config():
    from snakemake.utils import validate

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text(encoding="utf-8"))
    validated = copy.deepcopy(cfg)
    validate(validated, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"))
    assert load_config() == validated
