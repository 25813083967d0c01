# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""``bladerotor score``'s blade tip timing rows (issue 20 section 3).

Hand-built traces give the right-blade rule, the latency in revolutions and the combination
exactly; a 2-scenario version of config/suites/btt.yaml (a healthy machine and a 0.4 crack on
blade 2) is simulated, scored from the stored BTT stream through the monitor's BttMonitor, and
scored again with labels that name another blade: then it is no detection.
"""

import json
import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from bladerotor_ros.bench.btt_score import combine_traces, run_btt_detector
from bladerotor_ros.bench.dataset import generate
from bladerotor_ros.bench.scorecard import (
    build_scorecard,
    DetectorTrace,
    format_table,
    read_labels,
    score_dataset,
)
from bladerotor_ros.bench.suite import parse_suite

SUITE = Path(__file__).resolve().parents[1] / 'config' / 'suites' / 'btt.yaml'


def _labels(blades='[2]'):
    return pd.DataFrame([
        {'scenario_id': 'h', 'healthy': True, 'crack_onset_s': math.nan,
         'true_crack_depth_ratio': 0.0, 'duration_s': 100.0, 'true_crack_blades': '[]'},
        {'scenario_id': 'c', 'healthy': False, 'crack_onset_s': 50.0,
         'true_crack_depth_ratio': 0.3, 'duration_s': 100.0, 'true_crack_blades': blades}])


OPR = tuple(k * 0.02 for k in range(5000))  # 3000 rpm for 100 s


def test_an_alarm_naming_another_blade_is_no_detection():
    # c: blade 4 named at 55 s (wrong), then blades 2 and 4 at 60 s (right, not exactly)
    traces = [DetectorTrace('h', 100.0, ((20.0, True), (30.0, False)), ((1,), ()), OPR),
              DetectorTrace('c', 100.0, ((55.0, True), (60.0, True)), ((4,), (2, 4)), OPR)]
    card = build_scorecard(traces, _labels(), 'btt')
    entry = {r['scenario_id']: r for r in card.per_scenario}['c']
    assert entry['outcome'] == 'detected'
    assert entry['latency_s'] == pytest.approx(10.0)
    assert entry['latency_revolutions'] == 500  # OPR pulses in (50, 60] s
    assert entry['named_blades'] == [2, 4] and entry['wrong_blades_named'] == [[4]]
    assert dict(card.right_blade) == {'alarmed': 1, 'right': 0, 'exact': 0, 'wrong': 1,
                                      'rate': 0.0}
    assert card.false_alarms == 1
    # named the cracked blade alone from the start: right, exactly
    traces[1] = DetectorTrace('c', 100.0, ((52.0, True),), ((2,),), OPR)
    card = build_scorecard(traces, _labels(), 'btt')
    assert card.right_blade['right'] == card.right_blade['exact'] == 1
    assert card.latency_revolutions['median'] == 100
    # the labels name blade 0: the alarm naming blade 2 is not a detection
    card = build_scorecard(traces, _labels('[0]'), 'btt')
    entry = {r['scenario_id']: r for r in card.per_scenario}['c']
    assert entry['outcome'] == 'missed' and entry['wrong_blades_named'] == [[2]]
    assert dict(card.confusion)['fn'] == 1 and card.right_blade['rate'] == 0.0
    assert 'right blade named: 0 of 1' in format_table(card)


def test_the_combination_alarms_when_either_does():
    shaft = DetectorTrace('c', 100.0, ((70.0, True), (80.0, False)))
    btt = DetectorTrace('c', 100.0, ((55.0, True), (75.0, False)), ((4,), ()), OPR)
    both = combine_traces(shaft, btt)
    # 55 s BTT names 4 (on), 70 s the shaft too (on, names none), 80 s off
    assert both.changes == ((55.0, True), (70.0, True), (80.0, False))
    assert both.named == ((4,), None, ())
    card = build_scorecard([both, DetectorTrace('h', 100.0, ())], _labels(), 'either')
    entry = {r['scenario_id']: r for r in card.per_scenario}['c']
    # BTT's wrong blade is no detection, the shaft alarm at 70 s is
    assert entry['latency_s'] == pytest.approx(20.0) and entry['latency_revolutions'] == 1000
    assert card.false_alarms == 0 and dict(card.confusion)['tp'] == 1


def _tiny_suite():
    data = yaml.safe_load(SUITE.read_text())
    data.update(suite='btt_tiny', duration_s=16.0, seeds=[0],
                sweep={'crack_depth_ratio': [0.0, 0.4], 'crack_onset_s': [8.0]},
                detector={'btt_baseline_revolutions': 100, 'baseline_duration': 3.0,
                          'averages': 4})
    data['base'] = {**data['base'], 'scenario': ''}   # steady at 3200 rpm
    return parse_suite(data, 'btt_tiny')


@pytest.fixture(scope='module')
def client():
    from dask.distributed import Client, LocalCluster
    with LocalCluster(processes=False, n_workers=2, threads_per_worker=1,
                      dashboard_address=':0') as cluster, Client(cluster) as c:
        yield c


def test_btt_rows_of_a_tiny_btt_suite(tmp_path, client):
    suite = _tiny_suite()
    assert len(suite.scenarios()) == 2
    out = tmp_path / 'ds'
    report = generate(suite, out, client=client)
    assert report.ok
    card = score_dataset(out, 'builtin', client=client)
    btt = card.companions['btt']
    assert btt.failed == {} and btt.not_judged == {}, (btt.failed, btt.not_judged)
    assert btt.settings['btt_baseline_revolutions'] == 100  # the suite's detector settings
    per = {r['scenario_id']: r for r in btt.per_scenario}
    healthy, cracked = (s.scenario_id for s in suite.scenarios())
    assert per[healthy]['outcome'] == 'true negative'
    assert per[cracked]['outcome'] == 'detected', per[cracked]
    assert per[cracked]['named_blades'] == [2]
    # the window judged after the onset: its last revolution within 2 windows + margins
    assert 0 < per[cracked]['latency_revolutions'] <= 2 * 100 + 2 * 8 + 8
    assert dict(btt.right_blade) == {'alarmed': 1, 'right': 1, 'exact': 1, 'wrong': 0,
                                     'rate': 1.0}
    both = card.companions['builtin or btt']
    assert dict(both.confusion)['tp'] == 1 and both.false_alarms == 0
    assert both.latency_s['median'] <= btt.latency_s['median']
    table = format_table(card)
    assert 'detector btt: 2 scenarios scored' in table and 'right blade named: 1 of 1' in table
    json.dumps(card.to_dict())
    # the labels name another blade: the same run is scored as a miss
    labels = read_labels(out)
    labels['true_crack_blades'] = ['[]', '[0]']
    row = labels.to_dict('records')[1]
    run = run_btt_detector(btt.settings, str(out / row['store']), row)
    wrong = build_scorecard([run.trace], labels, 'btt')
    entry = wrong.per_scenario[0]
    assert entry['outcome'] == 'missed' and entry['wrong_blades_named'] == [[2]]
    assert wrong.right_blade['right'] == 0
