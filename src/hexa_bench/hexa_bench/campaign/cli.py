"""`hexa_campaign`: fly a campaign of seeded flights on Dask, and report what they found.

    hexa_campaign rotor-failures                      # an installed campaign, on this machine's cores
    hexa_campaign my.yaml --output results/mine --workers 2
    hexa_campaign my.yaml --scheduler tcp://10.0.0.1:8786   # on a running Dask cluster
    hexa_campaign my.yaml --output results/mine --resume    # complete an interrupted one
    hexa_campaign replay my.yaml 17                         # fly sample 17 through the ROS suite, and compare

The results folder holds `campaign.yaml` (the file flown), `flights.csv` (one row per flight:
index, every axis value, the seed, every metric), `summary.json`, `report.md`, `heatmap.png` and
`distributions.png`. Ctrl-C keeps every finished flight; `--resume` flies only the rest, and
refuses a folder holding another campaign. Exit status: 0 done, 1 refused or failed, 128 + the signal
when interrupted (130 for Ctrl-C).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from hexa_bench.campaign import engine, report
from hexa_bench.campaign.plans import installed, plans, vehicles_of
from hexa_bench.campaign.spec import CampaignError, load
from hexa_common.ros.parent_watch import gone_parent, orphaned_by


def main(argv: list[str] | None = None) -> int:
    arguments = sys.argv[1:] if argv is None else argv
    if arguments[:1] == ['replay']:
        from hexa_bench.campaign.replay import main as replay

        return replay(arguments[1:])
    parser = argparse.ArgumentParser(prog='hexa_campaign', description=__doc__.splitlines()[0],
                                     epilog='hexa_campaign replay <campaign> <index> flies one sample through the '
                                            'ROS suite and compares it with the pure loop (see its --help).')
    parser.add_argument('campaign', help='installed campaign name or path to a campaign YAML')
    parser.add_argument('--output', type=Path, help='results folder (default results/<campaign>-<time>)')
    parser.add_argument('--workers', type=int, help='worker processes of the embedded cluster (default: one a core)')
    parser.add_argument('--scheduler', help='address of a running Dask scheduler (tcp://host:port) to fly on')
    parser.add_argument('--resume', action='store_true', help='complete the campaign in --output')
    parser.add_argument('--no-figures', action='store_true', help='skip heatmap.png and distributions.png')
    parser.add_argument('--quiet', action='store_true', help='no live progress line')
    args = parser.parse_args(arguments)
    try:
        path = installed(args.campaign)
        campaign = load(path)
        vehicles = vehicles_of(campaign)
        if args.workers is not None and not 1 <= args.workers <= 256:
            raise CampaignError(f'--workers must be in [1, 256], got {args.workers}')
        output = args.output or Path('results') / f'{campaign.name}-{time.strftime("%Y%m%d-%H%M%S")}'
        _prepare(output, path, args.resume)
    except CampaignError as error:
        print(f'hexa_campaign: {error}', file=sys.stderr)
        return 1
    flights = plans(campaign, vehicles)
    where = args.scheduler or (f'{args.workers} local worker process(es)' if args.workers
                               else 'one local worker process per core')
    print(f'hexa_campaign: {campaign.name}: {campaign.size} flights of {campaign.duration:g} s on {where}; '
          f'results in {output}', flush=True)
    try:
        outcome = engine.run(flights, output, workers=args.workers, scheduler=args.scheduler,
                             progress=None if args.quiet else engine.progress_line)
    except (OSError, ValueError) as error:  # a cluster that cannot be reached, a flight that cannot start
        print(f'\nhexa_campaign: FAILED: {error}', file=sys.stderr)
        return 1
    if not args.quiet:
        print(file=sys.stderr)
    if outcome.interrupted or outcome.kept < outcome.total:
        cause = f' ({orphaned_by()})' if gone_parent() and outcome.interrupted == signal.SIGTERM else ''
        print(f'hexa_campaign: interrupted{cause}: {outcome.kept} of {outcome.total} flights in '
              f'{output / engine.TABLE}; hexa_campaign {args.campaign} --output {output} --resume completes it',
              file=sys.stderr)
        return 128 + outcome.interrupted if outcome.interrupted else 1
    rows = [report.parsed(row) for row in engine.read_table(output / engine.TABLE)]
    cells = report.write(output, campaign, rows, vehicles, {'wall_s': outcome.wall_s, 'flown': outcome.flown},
                         figures=not args.no_figures)
    held = sum(r['held'] for r in rows)
    print(f'hexa_campaign: done: {len(rows)} flights ({outcome.flown} flown now, {outcome.wall_s:.1f} s), '
          f'{held} held, {len(cells)} cells; report in {output / "report.md"}')
    return 0


def _prepare(output: Path, campaign_file: Path, resume: bool) -> None:
    """The results folder, with the campaign file it flies; a resume must find the same one there."""
    copy = output / 'campaign.yaml'
    text = campaign_file.read_text()
    if resume:
        if not copy.exists():
            raise CampaignError(f'--resume: {output} holds no campaign to resume')
        if copy.read_text() != text:
            raise CampaignError(f'--resume: {output} holds another campaign than {campaign_file}')
        return
    if (output / engine.TABLE).exists():
        raise CampaignError(f'{output} holds the flights of an earlier campaign: choose a new folder, or --resume')
    try:
        output.mkdir(parents=True, exist_ok=True)
        copy.write_text(text)
    except OSError as error:
        raise CampaignError(f'{output} cannot take the results: {error}') from None


if __name__ == '__main__':
    sys.exit(main())
