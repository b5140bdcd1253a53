"""The study's rotor-failure section: every single and pair of stops, for both layouts, against the papers."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from hexa_bench.study.authority import Authority


def failure_rows(tables: Mapping[str, Sequence[Authority]]) -> list[dict[str, object]]:
    """rotor_failures.csv: one row per layout and set of stopped rotors."""
    return [{'layout': layout, 'stopped': ' '.join(map(str, a.failed)) or 'none', 'acai': a.acai,
             'thrust_to_weight': a.thrust_to_weight, 'controllable': a.controllable,
             'carries_its_weight': a.can_carry_its_weight}
            for layout, table in tables.items() for a in table]


def failure_markdown(tables: Mapping[str, Sequence[Authority]]) -> list[str]:
    """The report's section: a table and the two papers' claims, each with its verdict."""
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
    lines += ['', '| claim | here |', '|---|---|', *_verdicts(tables), '']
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
