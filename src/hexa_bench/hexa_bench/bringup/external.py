"""`--controller external`: what the suite tells a controller of the user's own, per vehicle.

The suite then starts the world, the bench and the setpoints but no controller of its own, and
waits, as long as any start-up wait, for each vehicle to have a publisher of its commands and a
subscriber of its setpoints (`Suite._wait_for_external_controllers`), and for the bench to be matched
to that publisher (reliable: the bench records every command, and a best-effort one never matches
it); in lockstep the world waits
for every answer, so a slow controller slows the run and loses nothing.
"""

from __future__ import annotations

from hexa_common.ros.interface import COMMAND, ODOM, ROBOT_DESCRIPTION, SETPOINT


def external_contract(namespace: str, rotors: int, lockstep: bool) -> str:
    """What a controller of one vehicle reads and answers, in one paragraph (the lockstep contract is in
    docs/dynamics_node.md)."""
    answer = ('each odometry message with one command stamped with that odometry\'s header.stamp (the world '
              'waits for it before it steps)' if lockstep else 'at its own pace (header.stamp 0 or the sim time)')
    return (f'hexa_suite: --controller external: for {namespace}, read {ODOM.under(namespace)} ({ODOM.type_name}) and '
            f'{SETPOINT.under(namespace)} ({SETPOINT.type_name}, queued before t = 0), answer {answer} on '
            f'{COMMAND.under(namespace)} ({COMMAND.type_name}, reliable: velocity = {rotors} rotor speeds, rad/s); '
            f'the rotor layout is on {ROBOT_DESCRIPTION.under(namespace)}; use sim time (/clock)')
