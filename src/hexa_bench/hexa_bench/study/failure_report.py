"""The study's rotor-failure section: every single and pair of stops, for both layouts, against the papers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hexa_bench.study.authority import Authority
from hexa_control.control.allocation import YAW_MARGIN


def failure_rows(tables: Mapping[str, Sequence[Authority]]) -> list[dict[str, object]]:
    """rotor_failures.csv: one row per layout and set of stopped rotors."""
    return [{'layout': layout, 'stopped': ' '.join(map(str, a.failed)) or 'none', 'acai': a.acai,
             'thrust_to_weight': a.thrust_to_weight, 'controllable': a.controllable,
             'carries_its_weight': a.can_carry_its_weight, 'least_level_hover_yaw_torque': a.level_hover_yaw[0],
             'most_level_hover_yaw_torque': a.level_hover_yaw[1]}
            for layout, table in tables.items() for a in table]


def failure_markdown(tables: Mapping[str, Sequence[Authority]], izz: float) -> list[str]:
    """The report's section: a table, the two papers' claims with their verdicts, and what is left
    after each stop that loses full control (izz: the vehicle's yaw inertia, kg m^2)."""
    layouts = list(tables)
    header = ' | '.join(f'{name} ACAI | T/W' for name in layouts)
    lines = [
        '## Rotor failures (the paper\'s case for six rotors)',
        '',
        'The attainable set of thrust and torques at hover with rotors stopped, as in Du, Quan, Yang and Cai '
        '(arXiv 1403.5986): ACAI is the distance (N, N m) from the hover wrench to its boundary, > 0 when the '
        'hover stays fully controllable, yaw included; T/W the largest thrust with zero torque over the weight. '
        'Rotors are numbered counter-clockwise from the front left (30°) seen from above; spins + = counter-'
        'clockwise. `rotor_failures.csv` holds every figure.',
        '',
        f'| stopped | {header} |',
        '|---|' + '---|---|' * len(layouts),
    ]
    for row in zip(*tables.values()):
        cells = ' | '.join(f'{_index(a)} | {a.thrust_to_weight + 0.0:.3f}' for a in row)
        lines.append(f'| {" ".join(map(str, row[0].failed)) or "none"} | {cells} |')
    lines += ['', '| claim | here |', '|---|---|', *_verdicts(tables), '', *_without_full_control(tables, izz), '']
    return lines


def _without_full_control(tables: Mapping[str, Sequence[Authority]], izz: float) -> list[str]:
    """What a controller that gives up yaw is left with after each single stop that loses full control."""
    lines = ['Where a single stop loses full control, the controller gives up yaw and flies thrust, roll and '
             'pitch with the yaw torque nearest zero that level hover allows (the range below, N m):', '']
    for layout, table in tables.items():
        for entry in (a for a in table if len(a.failed) == 1 and not a.controllable):
            least, most = (0.0 if abs(t) <= YAW_MARGIN else t for t in entry.level_hover_yaw)
            if least == most == 0.0:
                outcome = 'no level hover is left'
            elif least <= 0.0 <= most:
                outcome = ('zero yaw torque is on the edge: level hover holds, but yaw can be pushed one way only, '
                           'so the heading is not controlled and the vehicle keeps the turn the stop gave it')
            else:
                needed = min(abs(least), abs(most))
                outcome = (f'level hover needs {needed:.4f} N m of yaw torque at least, so the vehicle yaws ever '
                           f'faster, at {needed / izz:.3f} rad/s² or more (the model has no aerodynamic yaw damping)')
            lines.append(f'- {layout}, rotor {entry.failed[0]} stopped: [{least:+.4f}, {most:+.4f}]; {outcome}.')
    return lines


def _verdicts(tables: Mapping[str, Sequence[Authority]]) -> list[str]:
    alternating, paired = tables['PNPNPN'], tables['PPNNPN']
    singles = [a for a in alternating if len(a.failed) == 1]
    lost = all(not a.controllable for a in singles)
    carried = all(a.can_carry_its_weight for a in singles)
    survivable = [a.failed[0] for a in paired if len(a.failed) == 1 and a.controllable]

    def verdict(ok: bool) -> str:
        return 'holds' if ok else 'does not hold'

    return [
        f'| PNPNPN is uncontrollable after any single stop, yet can carry its weight (Du, Quan and Cai, arXiv '
        f'1307.0276) | {verdict(lost and carried)}: ACAI {max(abs(a.acai) for a in singles):.1e} at most, '
        f'T/W {min(a.thrust_to_weight for a in singles):.3f} at least |',
        f'| PPNNPN keeps positive authority for some single stops (arXiv 1403.5986) | {verdict(bool(survivable))}: '
        f'rotors {", ".join(map(str, survivable)) or "none"} |',
        '| six rotors can manage an engine failure (the paper) | '
        + ('holds with full control for every single stop' if len(survivable) == len(singles) else
           f'partly: with full control only PPNNPN after rotors {", ".join(map(str, survivable)) or "none"}; '
           'PNPNPN only by giving up yaw (its thrust and roll and pitch torques remain)') + ' |',
    ]


def _index(entry: Authority) -> str:
    if entry.controllable:
        return f'{entry.acai:+.4f} ✓'
    return '0 (on the boundary)' if abs(entry.acai) < 1e-9 else f'{entry.acai:+.4f}'
