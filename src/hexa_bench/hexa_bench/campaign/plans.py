"""From a campaign's name or file to its flight plans: the file, the vehicles it names, one plan a sample.

`hexa_campaign` flies the plans; `hexa_campaign replay` flies one of them through the suite.
"""

from __future__ import annotations

from pathlib import Path

from hexa_bench.campaign.flight import FlightPlan
from hexa_bench.campaign.spec import Campaign, CampaignError
from hexa_common.core.vehicle import VehicleParameters


def installed(name: str) -> Path:
    """A campaign file: a path, or the name of one in hexa_bench's share/campaigns."""
    path = Path(name)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        return path
    from hexa_bench.bringup.graph import share

    return share('hexa_bench', 'campaigns') / f'{name}.yaml'


def vehicles_of(campaign: Campaign) -> dict[str, VehicleParameters]:
    """The vehicle figures of every vehicle file the campaign names, checked against its rotor axis."""
    from hexa_bench.bringup.graph import vehicle_figures

    out = {}
    for name in campaign.vehicles:
        try:
            out[name] = VehicleParameters(**vehicle_figures(name))
        except (OSError, ValueError, TypeError) as error:
            raise CampaignError(f'{campaign.source}: axes: vehicle {name!r}: {error}') from None
        largest = max(int(r) for r in campaign.grid['rotor'])
        if largest > out[name].rotor_count:
            raise CampaignError(f'{campaign.source}: axes: rotor {largest} of {name}, which has '
                                f'{out[name].rotor_count} rotors')
    return out


def plans(campaign: Campaign, vehicles: dict[str, VehicleParameters]) -> list[FlightPlan]:
    return [FlightPlan(s.index, vehicles[s.values['vehicle']], s.values, s.seed, campaign.duration,
                       campaign.altitude, campaign.crash_tilt_deg) for s in campaign.samples()]
