# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""The topic contract of doc/topics.md against bladerotor_ros.wire (names, types, QoS; version).

The contract's fingerprint (a hash of the contract table, the block header and the
ground-truth rules, with the version) is recorded next to each version in doc/topics.md's
changelog: a change of the contract without a new version and entry fails here.
"""

import dataclasses
import importlib
from pathlib import Path
import re

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from bladerotor_ros.common import diagnostic_keys
from bladerotor_ros.model.results import GroundTruth
from bladerotor_ros.wire.blocks import BLOCK_HEADER_FIELDS, CONTRACT_VERSION
from bladerotor_ros.wire.contract import (
    CONTRACT,
    contract_description,
    contract_fingerprint,
    contract_rows,
    describe_qos,
)
from bladerotor_ros.wire.ground_truth import TRUTH_RULES
from bladerotor_ros.wire.monitor_outputs import parse_crack_status
from bladerotor_ros.wire.topics import alarm_qos, ground_truth_qos, sensor_qos

DOC = Path(__file__).resolve().parents[1] / 'doc' / 'topics.md'


def _contract_rows() -> list[str]:
    text = DOC.read_text()
    section = text.split('## Contract', 1)[1].split('\n## ', 1)[0]
    return [line for line in section.splitlines() if line.startswith('| `')]


def _section(title: str) -> str:
    return DOC.read_text().split(f'\n## {title}\n', 1)[1].split('\n## ', 1)[0]


def _changelog() -> list[tuple[int, str | None]]:
    """Return (version, fingerprint or None) of every '### Version' entry, in file order."""
    return [(int(v), fp or None) for v, fp in re.findall(
        r'^### Version (\d+) \(\d{4}-\d\d-\d\d\)(?:, fingerprint `([0-9a-f]{12})`)?$',
        _section('Contract changes'), flags=re.M)]


def test_the_documented_contract_is_the_codes():
    assert _contract_rows() == contract_rows()
    assert len(contract_rows()) == len(CONTRACT)
    assert contract_rows()[0] == (
        '| `sensors/lateral` | `std_msgs/msg/Float64MultiArray` | rig | '
        'best effort, volatile, keep last 10 | sensor block `x[m],y[m]` |')


def test_the_changelog_records_the_current_contract_under_the_current_version():
    """Changing the contract (table, header, ground truth) needs a new version and entry."""
    entries = _changelog()
    versions = [v for v, _ in entries]
    assert versions == list(range(CONTRACT_VERSION, 0, -1)), (
        f'doc/topics.md "Contract changes" must list versions {CONTRACT_VERSION}..1, newest '
        f'first (CONTRACT_VERSION in bladerotor_ros/wire/blocks.py): found {versions}')
    newest, recorded = entries[0]
    assert recorded == contract_fingerprint(), (
        f'the wire contract differs from the one recorded for version {newest} '
        f'(fingerprint {recorded}, now {contract_fingerprint()}): set CONTRACT_VERSION = '
        f'{newest + 1} in bladerotor_ros/wire/blocks.py and add "### Version {newest + 1} '
        f'(YYYY-MM-DD), fingerprint `{contract_fingerprint(newest + 1)}`" with what changed '
        'to doc/topics.md\'s Contract changes')
    fingerprints = [fp for _, fp in entries if fp]
    assert len(set(fingerprints)) == len(fingerprints)


def test_the_fingerprint_follows_every_part_of_the_contract(monkeypatch):
    """A change of the table, the block header, a truth rule or the version changes it."""
    from bladerotor_ros.wire import contract

    base = contract_fingerprint()
    assert contract_fingerprint() == base and len(base) == 12
    assert contract_fingerprint(CONTRACT_VERSION + 1) != base
    changes = [
        ('CONTRACT', CONTRACT[:-1]),
        ('CONTRACT', (dataclasses.replace(CONTRACT[0], qos='latched'),) + CONTRACT[1:]),
        ('BLOCK_HEADER_FIELDS', BLOCK_HEADER_FIELDS[:3]),
        ('TRUTH_RULES', {**TRUTH_RULES, 'crack_open_fraction': 'a number in [0, 1]'}),
        ('TRUTH_RULES', {k: v for k, v in TRUTH_RULES.items() if k != 'scenario'}),
    ]
    seen = {base}
    for name, value in changes:
        with monkeypatch.context() as m:
            m.setattr(contract, name, value)
            changed = contract_fingerprint()
        assert changed not in seen, name
        seen.add(changed)
    assert contract_fingerprint() == base


def test_every_ground_truth_key_has_a_rule_and_is_documented():
    assert set(TRUTH_RULES) == {'contract_version', *GroundTruth._WIRE}
    section = _section('Topics and services').split('### Ground truth', 1)[1].split('\n### ', 1)[0]
    for key in TRUTH_RULES:
        assert f'`{key}`' in section, key
    assert f'ground truth contract_version: {TRUTH_RULES["contract_version"]}' in (
        contract_description())


def test_the_block_header_is_the_documented_one():
    section = _section('Topics and services').split('### Sensor block layout', 1)[1]
    layout = section.split('```', 2)[1]
    assert f'layout.data_offset = {len(BLOCK_HEADER_FIELDS)}' in layout
    assert 'data = [' + ', '.join(BLOCK_HEADER_FIELDS) + ',' in ' '.join(layout.split())


def test_qos_texts_describe_the_profiles():
    # written out by hand from the ROS documentation of each policy
    assert describe_qos(sensor_qos()) == 'best effort, volatile, keep last 10'
    assert describe_qos(ground_truth_qos()) == 'reliable, transient local, keep last 1'
    assert describe_qos(alarm_qos()) == describe_qos(ground_truth_qos())
    assert describe_qos(10) == 'reliable, volatile, keep last 10'


def test_every_contract_type_exists():
    for e in CONTRACT:
        package, kind, name = e.type.split('/')
        module = importlib.import_module(f'{package}.{kind}')
        assert hasattr(module, name), e.type


def test_every_status_key_is_documented():
    text = DOC.read_text()
    for name in ('CRACK_DETECTED_KEY', 'LEARNING_BASELINE_KEY', 'TIME_KEY', 'ACTIVE_ORDERS_KEY'):
        assert f'`{getattr(diagnostic_keys, name)}`' in text, name
    for field in diagnostic_keys.INDICATOR_FIELDS:
        assert f'`{field}`' in text, field


def test_crack_status_keys_round_trip():
    status = DiagnosticStatus(level=DiagnosticStatus.WARN, name='/monitor: crack',
                              message='x 13x active')
    status.values = [KeyValue(key=k, value=v) for k, v in (
        ('crack_detected', 'false'), ('learning_baseline', 'false'), ('time_s', '12.500'),
        ('x.13x.over_baseline_db', '14.2'), ('x.13x.active', 'true'),
        ('torsion_angle.7x.over_baseline_db', ''), ('x.1x.amplitude', '1e-05'))]
    crack = parse_crack_status(status)
    assert crack is not None
    assert (crack.time_s, crack.level, crack.learning, crack.crack_detected) == (
        12.5, 'WARN', False, False)
    assert crack.indicators_db == {'x_13x': 14.2}
    assert crack.message == 'x 13x active'
    assert diagnostic_keys.split_indicator_key('torsion_angle.7x.snr_db') == (
        'torsion_angle', 7, 'snr_db')
    assert diagnostic_keys.split_indicator_key('time_s') is None
    no_time = DiagnosticStatus(name='/monitor: crack')
    assert parse_crack_status(no_time) is None


def test_the_fingerprint_follows_every_documented_diagnostics_key(monkeypatch):
    """A key of the crack or BTT status, a judgement value or a BTT phase changes it."""
    base = contract_fingerprint()
    seen = {base}
    for name in ('CRACK_KEYS', 'TRANSIENT_KEYS', 'JUDGEMENT_MODES', 'INDICATOR_FIELDS',
                 'BTT_KEYS', 'BTT_BLADE_FIELDS', 'BTT_PHASES'):
        with monkeypatch.context() as m:
            m.setattr(diagnostic_keys, name, getattr(diagnostic_keys, name)[:-1])
            changed = contract_fingerprint()
        assert changed not in seen, name
        seen.add(changed)
    with monkeypatch.context() as m:  # a renamed key, not only a dropped one
        m.setattr(diagnostic_keys, 'TRANSIENT_KEYS',
                  ('judgment',) + diagnostic_keys.TRANSIENT_KEYS[1:])
        assert contract_fingerprint() not in seen
    assert contract_fingerprint() == base


def _contract_key(key: str, per_item: str, fields: tuple[str, ...], plain: set) -> bool:
    if key in plain:
        return True
    head, _, field = key.rpartition('.')
    return field in fields and re.fullmatch(per_item, head) is not None


def test_the_crack_status_writes_only_contract_keys_and_judgements():
    """Every key the analysis writes in the crack status is a key of the contract."""
    import typing

    from bladerotor_ros.analysis.indicators import CrackAssessment
    from bladerotor_ros.analysis.transients import DetectorState, JudgingMode

    assert typing.get_args(JudgingMode) == diagnostic_keys.JUDGEMENT_MODES
    plain = set(diagnostic_keys.CRACK_KEYS) | set(diagnostic_keys.TRANSIENT_KEYS)
    for mode in typing.get_args(JudgingMode):
        state = DetectorState(mode, 'speed changing at +50.0 rpm/s', 2900.0, 50.0, 2900.0,
                              (2900.0, 4900.0))
        assessment = CrackAssessment(
            level='OK', crack_detected=False,
            learning=mode == 'learning', time_s=12.5, readings=(), active_keys=(),
            one_x={'x': 1e-5}, message='healthy', state=state)
        kv = dict(assessment.key_values())
        assert set(diagnostic_keys.TRANSIENT_KEYS) <= set(kv)
        assert kv[diagnostic_keys.JUDGEMENT_KEY] == mode
        for key in kv:
            assert _contract_key(key, r'[a-z_]+\.\d+x', diagnostic_keys.INDICATOR_FIELDS,
                                 plain), key


def test_the_btt_status_writes_only_contract_keys_and_phases():
    import typing

    import numpy as np

    from bladerotor_ros.analysis.btt import blade_state, BttConfig
    from bladerotor_ros.analysis.btt_monitor import BttBladeResults, BttMonitor, BttPhase
    from bladerotor_ros.analysis.btt_status import btt_status

    assert typing.get_args(BttPhase) == diagnostic_keys.BTT_PHASES
    plain = set(diagnostic_keys.BTT_KEYS)
    _, _, waiting = btt_status(None)
    assert dict(waiting) == {'btt_phase': 'waiting'}
    blades = 3
    nan = np.full(blades, np.nan)
    result = BttBladeResults(
        phase='judging', time_s=4.0, speed_rad_s=303.7, revolutions=48,
        static_deflection_m=np.full(blades, 1e-5), static_deflection_se_m=nan,
        static_change_m=nan, static_z=nan, frequency_change_rel=nan, frequency_z=nan,
        cracked=np.array([True, False, False]), decision=None, message='blade 0')
    monitor = BttMonitor(BttConfig(blade_count=blades))
    monitor.latest, monitor.baseline = result, blade_state(blade_count=blades)
    assert monitor.phase == 'judging'
    _, _, values = btt_status(monitor)
    kv = dict(values)
    assert kv['btt_phase'] in diagnostic_keys.BTT_PHASES
    assert kv['btt_cracked_blades'] == '0'
    for key in kv:
        assert _contract_key(key, r'blade\.\d+', diagnostic_keys.BTT_BLADE_FIELDS, plain), key


def test_every_diagnostics_key_of_the_contract_is_documented():
    text = DOC.read_text().split('\n## Contract (', 1)[1].split('\n## ', 1)[0]
    for key in (*diagnostic_keys.CRACK_KEYS, *diagnostic_keys.TRANSIENT_KEYS,
                *diagnostic_keys.JUDGEMENT_MODES, *diagnostic_keys.BTT_KEYS,
                *diagnostic_keys.BTT_PHASES):
        assert f'`{key}`' in text, key
    for field in diagnostic_keys.BTT_BLADE_FIELDS:  # written `blade.<b>.f` or `.f`
        assert f'.{field}`' in text, field
