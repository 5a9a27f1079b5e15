"""The database records the torque split it composes every architecture with (issue 11), and a
file built with the old model (version 1, no split in its settings) is refused with the reason."""

from __future__ import annotations

import json
from pathlib import Path

import bevtarget
from bevtarget.architecture import DATABASE_TORQUE_SPLIT, compose_vehicle
from bevtarget.database.build import _canonical, _check_match, build_settings


def test_settings_record_the_split_and_every_architecture_uses_it():
    cfg = build_settings()
    assert cfg["torque_split"] == DATABASE_TORQUE_SPLIT == "efficiency"
    assert compose_vehicle("8333333022022").control.torque_split == DATABASE_TORQUE_SPLIT


def test_a_database_of_the_old_model_is_refused_naming_version_and_split():
    cfg = build_settings()
    expected = {"catalog_hash": "h", "model_version": str(bevtarget.MODEL_VERSION), "settings": _canonical(cfg)}
    old = {k: v for k, v in cfg.items() if k != "torque_split"}
    meta = {"catalog_hash": "h", "model_version": "1", "settings": json.dumps(old)}
    diffs = _check_match(Path("old.duckdb"), meta, expected)
    text = "\n".join(diffs)
    assert f"model version: file has '1', now '{bevtarget.MODEL_VERSION}'" in text
    assert "torque_split: file None, now 'efficiency'" in text
