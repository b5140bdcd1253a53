"""The committed headline table (docs/findings/rotor-failures/, by `bash scripts/rotor_failure_campaign.sh`)
is the installed campaign's: every one of its samples, drawn as the campaign draws them, and summary.json
and report.md recomputed from those rows. A table edited by hand, or left from another campaign, fails."""

import csv
import json
import math
from pathlib import Path

from hexa_bench.campaign.plans import installed, vehicles_of
from hexa_bench.campaign.report import cells, parsed
from hexa_bench.campaign.spec import load

FOUND = Path(__file__).resolve().parents[1] / 'docs' / 'findings' / 'rotor-failures'


def _raw():
    with (FOUND / 'flights.csv').open(newline='') as stream:
        return list(csv.DictReader(stream))


def _table():
    return [parsed(row) for row in _raw()]


def test_the_committed_table_holds_every_sample_of_the_installed_campaign():
    path = installed('rotor-failures')
    assert (FOUND / 'campaign.yaml').read_text() == path.read_text()
    campaign = load(path)
    raw = _raw()
    assert campaign.size == len(raw) == 2 * 6 * 3 * 20
    for sample, text, row in zip(campaign.samples(), raw, _table(), strict=True):
        assert int(text['index']) == sample.index and int(text['seed']) == sample.seed  # seeds are 64-bit: as text
        for axis, value in sample.values.items():
            assert row[axis] == value or math.isclose(float(row[axis]), float(value), rel_tol=1e-15), (axis, row)


def test_the_committed_summary_and_report_are_the_rows_recomputed():
    campaign = load(installed('rotor-failures'))
    recomputed = cells(campaign, _table(), vehicles_of(campaign))
    summary = json.loads((FOUND / 'summary.json').read_text())
    assert summary['flights'] == summary['samples'] == 720 and len(summary['cells']) == len(recomputed) == 36
    for committed, fresh in zip(summary['cells'], recomputed, strict=True):
        assert committed.keys() == fresh.keys()
        for key, value in fresh.items():
            if isinstance(value, float) and math.isnan(value):
                assert committed[key] is None or math.isnan(committed[key]), key
            elif key == 'acai':
                # From the vehicle's figures through LAPACK's SVD, whose last bits move with the CPU's kernels
                # and even the arrays' alignment in one process (a fresh clone's run read -2.8e-17 N where
                # the file holds -5.6e-17): round-off of a 15 N weight. Every other cell is the committed rows'.
                assert math.isclose(committed[key], value, rel_tol=1e-9, abs_tol=1e-9), (key, committed, fresh)
            else:
                assert committed[key] == value, (key, committed, fresh)
    report = (FOUND / 'report.md').read_text()
    assert sum(line.startswith('| firefly') for line in report.splitlines()) == 36
