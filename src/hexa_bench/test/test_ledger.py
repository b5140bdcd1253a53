"""The bench's ledger: one copy of each stamp, and the stamp up to which every state is held."""

from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from hexa_bench.recording.ledger import RecordLedger
from hexa_common.ros.cdr.layout import serialized_stamp_ns as stamp_ns
from hexa_common.ros.conversions import time_from_ns

STATES = ('/a/odom', '/a/pose', '/b/odom', '/b/pose')


def test_stamp_is_read_from_the_serialised_header():
    msg = JointState()
    msg.header.stamp = time_from_ns(12_345_678_901)
    assert stamp_ns(serialize_message(msg)) == 12_345_678_901


def test_repeats_are_skipped_and_counted():
    ledger = RecordLedger(STATES)
    assert ledger.accept('/a/odom', 0) and not ledger.accept('/a/odom', 0)
    assert ledger.accept('/a/odom', 4) and not ledger.accept('/a/odom', 0)
    assert ledger.counts['/a/odom'] == 2 and ledger.repeats['/a/odom'] == 2


def test_recorded_stamp_waits_for_every_state_topic():
    ledger = RecordLedger(STATES)
    for topic in STATES[:-1]:
        ledger.accept(topic, 0)
        assert not ledger.advance() and ledger.recorded_ns == -1
    ledger.accept('/b/pose', 0)
    assert ledger.advance() and ledger.recorded_ns == 0
    assert not ledger.advance()  # nothing new


def test_clock_and_commands_are_waited_for_when_someone_publishes_them():
    ledger = RecordLedger(STATES, ['/clock'], ['/a/command', '/shadow/command'])
    for topic in STATES:
        ledger.accept(topic, 0)
    assert not ledger.advance()  # the clock has a publisher and is not heard yet
    assert ledger.advance(lambda topic: False) and ledger.recorded_ns == 0  # nobody publishes: not waited for
    ledger = RecordLedger(STATES, ['/clock'], ['/a/command', '/shadow/command'])
    for topic in STATES:
        ledger.accept(topic, 0)
    published = {'/clock', '/a/command'}.__contains__  # nobody publishes the shadow's commands
    ledger.accept('/clock', 0)
    assert ledger.advance(published) and ledger.recorded_ns == 0  # no answer is due yet at t = 0
    for topic in STATES:
        ledger.accept(topic, 4)
    ledger.accept('/clock', 4)
    assert not ledger.advance(published)  # the answer to the state at 0 has a publisher and is missing
    ledger.accept('/a/command', 0)
    assert ledger.advance(published) and ledger.recorded_ns == 4
    for topic in STATES:
        ledger.accept(topic, 8)
    assert not ledger.advance(published)  # the /clock of stamp 8 is missing
    ledger.accept('/clock', 8)
    assert not ledger.advance(published)  # the answer to the state at 4 is missing
    ledger.accept('/a/command', 4)
    assert ledger.advance(published) and ledger.recorded_ns == 8


def test_the_first_word_waits_a_while_for_a_clock_that_has_not_matched_yet():
    """The world's /clock writer can match after its state writers: the first word waits for it, bounded."""
    now = [100.0]
    ledger = RecordLedger(STATES, ['/clock'], clock_grace=2.0, now=lambda: now[0])
    nobody = lambda topic: False  # noqa: E731 - the recorder's view: no /clock publisher matched yet
    for topic in STATES:
        ledger.accept(topic, 0)
    assert not ledger.advance(nobody)  # the grace begins at this first try
    now[0] = 101.9
    assert not ledger.advance(nobody)
    ledger.accept('/clock', 0)  # it matched, and the world's republish brought the clock at t = 0
    assert ledger.advance(nobody) and ledger.recorded_ns == 0
    for topic in STATES:
        ledger.accept(topic, 4)
    assert not ledger.advance(nobody)  # heard once: waited for at every stamp, as before

    late = RecordLedger(STATES, ['/clock'], clock_grace=2.0, now=lambda: now[0])
    for topic in STATES:
        late.accept(topic, 0)
    assert not late.advance(nobody)
    now[0] = 104.0  # past the grace: a world without /clock is not waited for, after 2 s
    assert late.advance(nobody) and late.recorded_ns == 0
    for topic in STATES:
        late.accept(topic, 4)
    assert late.advance(nobody) and late.recorded_ns == 4  # and never again
