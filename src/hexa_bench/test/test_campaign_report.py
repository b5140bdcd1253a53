"""A campaign's report counts what was flown: per cell the hold rate, the medians and 95th percentiles of
altitude loss (flights that did not crash) and recovery time (flights that held), against an
interpolation written here, and the controllability of the stop beside them."""

import math

from hexa_bench.campaign.report import cells
from hexa_bench.campaign.spec import load
from hexa_common.core.vehicle import VehicleParameters

FIREFLY = VehicleParameters()
PPNNPN = VehicleParameters(rotor_directions=(1, 1, -1, -1, 1, -1))
CAMPAIGN = ('seed: 4\nduration: 10.0\naxes:\n  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n  rotor: [1, 5]\n'
            '  failure_time: [4.0]\n  repeats: 5\n')


def linear_percentile(values, q):
    """The q-th percentile by linear interpolation between closest ranks (numpy's default, written out)."""
    ordered = sorted(values)
    position = (len(ordered) - 1) * q / 100.0
    low = math.floor(position)
    high = min(low + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


def _rows(campaign):
    """Made-up metrics per sample: in each cell flight 0 crashes, flight 1 does not hold, the rest hold."""
    rows = []
    for sample in campaign.samples():
        k = sample.index % 5
        crashed, held = k == 0, k >= 2
        rows.append({'index': sample.index, **sample.values, 'seed': sample.seed, 'held': held, 'crashed': crashed,
                     'altitude_loss_m': math.nan if crashed else 0.01 * (sample.index + 1),
                     'recovery_time_s': 0.1 * k * (1 + sample.index % 2) if held else math.nan})
    return rows


def test_each_cell_counts_its_flights_and_spreads_only_what_the_figure_is_of(tmp_path):
    path = tmp_path / 'c.yaml'
    path.write_text(CAMPAIGN)
    campaign = load(path)
    rows = _rows(campaign)
    table = cells(campaign, rows, {'firefly.yaml': FIREFLY, 'firefly_ppnnpn.yaml': PPNNPN})
    assert [(c['vehicle'], c['rotor']) for c in table] == [('firefly.yaml', 1), ('firefly.yaml', 5),
                                                           ('firefly_ppnnpn.yaml', 1), ('firefly_ppnnpn.yaml', 5)]
    for cell in table:
        members = [r for r in rows if (r['vehicle'], r['rotor']) == (cell['vehicle'], cell['rotor'])]
        losses = [r['altitude_loss_m'] for r in members if not r['crashed']]
        recoveries = [r['recovery_time_s'] for r in members if r['held']]
        assert cell['flights'] == 5 and cell['hold_rate'] == 3 / 5
        assert math.isclose(cell['altitude_loss_median_m'], linear_percentile(losses, 50), rel_tol=1e-12)
        assert math.isclose(cell['altitude_loss_p95_m'], linear_percentile(losses, 95), rel_tol=1e-12)
        assert math.isclose(cell['recovery_median_s'], linear_percentile(recoveries, 50), rel_tol=1e-12)
        assert math.isclose(cell['recovery_p95_s'], linear_percentile(recoveries, 95), rel_tol=1e-12)
    # The study's controllability table: the Firefly keeps no full control after any stop, PPNNPN after 1 to 4.
    assert [c['controllable'] for c in table] == [False, False, True, False]
    assert table[2]['acai'] > 0.0 and all(c['acai'] < 1e-9 for c in table if not c['controllable'])


def test_a_cell_where_nothing_held_has_no_recovery_figures(tmp_path):
    path = tmp_path / 'c.yaml'
    path.write_text(CAMPAIGN)
    campaign = load(path)
    rows = [{**r, 'held': False, 'recovery_time_s': math.nan} for r in _rows(campaign)]
    table = cells(campaign, rows, {'firefly.yaml': FIREFLY, 'firefly_ppnnpn.yaml': PPNNPN})
    assert all(c['hold_rate'] == 0.0 and math.isnan(c['recovery_median_s']) and math.isnan(c['recovery_p95_s'])
               for c in table)
