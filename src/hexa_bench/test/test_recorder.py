"""The bench's bag writer: a clean close gives a normal bag, a SIGKILL at any moment a bag that recovers whole."""

import pathlib
import random
import subprocess
import sys
import threading
import time

import pytest
import yaml
from rosbags.highlevel import AnyReader

from hexa_bench.recording.bag_metadata import metadata_information, metadata_text, new_topic
from hexa_bench.recording.bag_recovery import is_whole, recover_cut_bag
from hexa_bench.recording.recorder import CHECKPOINT_PERIOD, LATCHED_QOS, TYPESTORE, BagRecorder, read_raw

WRITER = '''
import sys, time, pathlib
from hexa_bench.recording.recorder import BagRecorder, TYPESTORE
Header, Time = TYPESTORE.types['std_msgs/msg/Header'], TYPESTORE.types['builtin_interfaces/msg/Time']
recorder = BagRecorder(pathlib.Path(sys.argv[1]))
k = 0
while True:
    data = TYPESTORE.serialize_cdr(Header(stamp=Time(sec=0, nanosec=k), frame_id='hexa' * 50), 'std_msgs/msg/Header')
    recorder.write('/header', 'std_msgs/msg/Header', bytes(data), k)
    print(k, time.monotonic(), flush=True)  # written at this moment (CLOCK_MONOTONIC is system-wide)
    k += 1
    time.sleep(float(sys.argv[2]))  # 0: as fast as it can, a full 1 MiB chunk every few ms
'''


def _header(k: int, frame_id: str = 'x') -> bytes:
    header = TYPESTORE.types['std_msgs/msg/Header'](stamp=TYPESTORE.types['builtin_interfaces/msg/Time'](
        sec=0, nanosec=k), frame_id=frame_id)
    return bytes(TYPESTORE.serialize_cdr(header, 'std_msgs/msg/Header'))


def _stamps(bag: pathlib.Path) -> list[int]:
    """The stamps of a bag's messages, read whole or cut (`read_raw`)."""
    return [TYPESTORE.deserialize_cdr(data, 'std_msgs/msg/Header').stamp.nanosec for _t, _s, data in read_raw(bag)]


def _stamps_as_rosbags_reads_them(bag: pathlib.Path) -> list[int]:
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        return [reader.deserialize(data, c.msgtype).stamp.nanosec for c, _t, data in reader.messages()]


def test_a_closed_bag_holds_every_message_once(tmp_path):
    recorder = BagRecorder(tmp_path / 'bag')
    for k in range(3000):
        recorder.write('/header', 'std_msgs/msg/Header', _header(k), k)
        if k % 700 == 0:
            recorder.checkpoint()  # interim footers in between must not survive the close
    recorder.close()
    assert _stamps(tmp_path / 'bag') == _stamps_as_rosbags_reads_them(tmp_path / 'bag') == list(range(3000))


def test_a_bag_opens_before_its_first_message_and_between_checkpoints(tmp_path):
    recorder = BagRecorder(tmp_path / 'bag')
    recorder.write('/header', 'std_msgs/msg/Header', _header(0), 0)
    recorder.checkpoint()
    assert _stamps(tmp_path / 'bag') == [0]  # the open bag, as a SIGKILL now would leave it
    recorder.write('/header', 'std_msgs/msg/Header', _header(1), 1)
    recorder.close()
    assert _stamps(tmp_path / 'bag') == [0, 1]


def test_a_writer_killed_at_random_moments_leaves_a_bag_with_all_but_its_last_moments(tmp_path):
    seed = random.randrange(10**6)
    print(f'seed {seed}')  # a failure reproduces with random.Random(seed)
    moments = random.Random(seed)
    for attempt in range(3):
        bag = tmp_path / f'bag{attempt}'
        pause = '0' if attempt == 2 else '0.001'
        writer = subprocess.Popen([sys.executable, '-c', WRITER, str(bag), pause], stdout=subprocess.PIPE, text=True)
        lines = []  # read as they come, so the writer never waits on a full pipe
        reader = threading.Thread(target=lambda out=writer.stdout, got=lines: got.extend(out), daemon=True)
        reader.start()
        deadline = time.monotonic() + 30.0
        while not lines:
            assert writer.poll() is None and time.monotonic() < deadline, 'the writer did not start'
            time.sleep(0.01)  # polling for its first line
        time.sleep(moments.uniform(1.2, 2.5))  # the random moment of the kill, not a synchronisation
        writer.kill()
        killed_at = time.monotonic()
        writer.wait(timeout=10)
        reader.join(timeout=10)
        written = [line.split() for line in lines if len(line.split()) == 2]
        assert not is_whole(next(bag.glob('*.mcap')))  # cut: no footer until the recovery
        stamps = _stamps(bag)  # read as it is, record by record
        assert recover_cut_bag(bag).messages == len(stamps)
        assert _stamps_as_rosbags_reads_them(bag) == stamps  # whole again: any reader opens it
        before = [int(k) for k, at in written if float(at) < killed_at - 1.0]
        assert before, 'nothing was written a second before the kill'
        assert stamps == list(range(len(stamps))), f'seed {seed}: a gap or a repeat'
        assert len(stamps) >= len(before), f'seed {seed}: lost {len(before) - len(stamps)} messages older than 1 s'
        lost = [float(at) for k, at in written if int(k) >= len(stamps)]
        oldest_lost = killed_at - min(lost) if lost else 0.0
        print(f'kill {attempt}: {len(stamps)} of {len(written)} messages readable; the {len(lost)} lost were '
              f'written in the last {oldest_lost:.3f} s (checkpoints every {CHECKPOINT_PERIOD} s)')


def test_a_file_cut_at_any_byte_reads_and_recovers_to_a_prefix_of_its_messages(tmp_path):
    """A SIGKILL may end the file anywhere: every cut of a recording's file reads as the messages before it,
    and (every 13th cut, and the last, for time) recovers to a whole file that rosbags reads the same."""
    recorder = BagRecorder(tmp_path / 'bag')
    for k in range(25):
        recorder.write('/header', 'std_msgs/msg/Header', _header(k, 'x' * (k % 7)), k)
    recorder.checkpoint()
    whole = next((tmp_path / 'bag').glob('*.mcap')).read_bytes()
    recorder.close()
    metadata = (tmp_path / 'bag' / 'metadata.yaml').read_text()
    cut_bag = tmp_path / 'cut'
    cut_bag.mkdir()
    kept = []
    for cut in range(len(whole) + 1):
        (cut_bag / 'metadata.yaml').write_text(metadata)
        (cut_bag / 'bag.mcap').write_bytes(whole[:cut])
        stamps = _stamps(cut_bag)
        assert stamps == list(range(len(stamps))), f'cut at {cut}: not a prefix'
        kept.append(len(stamps))
        if cut % 13 == 0 or cut == len(whole):
            recovery = recover_cut_bag(cut_bag)
            assert recovery is not None and is_whole(recovery.path)
            assert recovery.messages == len(stamps) and _stamps_as_rosbags_reads_them(cut_bag) == stamps
            assert f'message_count: {len(stamps)}' in (cut_bag / 'metadata.yaml').read_text()
    # Every message whose record ends before the cut is kept: the counts climb one by one to all 25.
    assert sorted(set(kept)) == list(range(26)) and kept == sorted(kept)


def test_the_cut_file_is_kept_and_a_file_that_is_no_mcap_is_refused_and_left_alone(tmp_path):
    from hexa_bench.recording.bag_recovery import NotAnMcapFileError, main

    recorder = BagRecorder(tmp_path / 'bag')
    for k in range(5):
        recorder.write('/header', 'std_msgs/msg/Header', _header(k), k)
    recorder.checkpoint()
    cut = (tmp_path / 'bag' / 'bag.mcap').read_bytes()[:-3]
    (tmp_path / 'bag' / 'bag.mcap').write_bytes(cut)
    recovery = recover_cut_bag(tmp_path / 'bag')
    assert recovery.kept.read_bytes() == cut and recovery.messages == 4  # the cut one kept; its last record cut
    assert _stamps_as_rosbags_reads_them(tmp_path / 'bag') == list(range(4))
    garbage = tmp_path / 'garbage'
    garbage.mkdir()
    (garbage / 'metadata.yaml').write_text('x')
    (garbage / 'bag.mcap').write_bytes(b'not an mcap file at all, just bytes')
    with pytest.raises(NotAnMcapFileError, match='not an MCAP file'):
        recover_cut_bag(garbage)
    assert (garbage / 'bag.mcap').read_bytes() == b'not an mcap file at all, just bytes'
    (tmp_path / 'empty').mkdir()
    (tmp_path / 'empty' / 'metadata.yaml').write_text('x')
    assert main([str(garbage)]) == 1 and main([str(tmp_path / 'empty')]) == 1 and main([]) == 2



def test_metadata_text_is_the_whole_information_dumped_at_once_as_the_counts_change():
    """Each topic's unchanging part is dumped once (`TopicRecord.entry_yaml`); the text must stay what
    dumping the whole information gives, count after count, for topics stored, latched and still empty."""
    topics = [new_topic('/hexa1/odom', 'nav_msgs/msg/Odometry', []),
              new_topic('/hexa1/robot_description', 'std_msgs/msg/String', [LATCHED_QOS]),
              new_topic('/tf', 'tf2_msgs/msg/TFMessage', []),
              new_topic('/hexa2/command/motor_speed', 'sensor_msgs/msg/JointState', [])]
    for receive_ns in (7, 3, 1_000_000_007):
        topics[0].add(receive_ns)
        topics[3].add(receive_ns + 1)
        if receive_ns == 3:
            topics[1].add(receive_ns)
        whole = yaml.dump({'rosbag2_bagfile_information': metadata_information('b.mcap', topics)},
                          default_flow_style=False, sort_keys=False)
        assert metadata_text('b.mcap', topics) == whole
    information = yaml.safe_load(metadata_text('b.mcap', topics))['rosbag2_bagfile_information']
    assert [t['message_count'] for t in information['topics_with_message_count']] == [3, 1, 0, 3]
    assert information['message_count'] == 7
    assert metadata_text('b.mcap', []) == yaml.dump(
        {'rosbag2_bagfile_information': metadata_information('b.mcap', [])}, default_flow_style=False,
        sort_keys=False)


def test_rosbags_reads_the_metadata_the_recorder_writes(tmp_path):
    recorder = BagRecorder(tmp_path / 'bag')
    for k in range(5):
        recorder.write('/header', 'std_msgs/msg/Header', _header(k), 10 + k)
    recorder.write('/latched', 'std_msgs/msg/Header', _header(0), 20, latched=True)
    recorder.close()
    metadata = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in metadata['rosbag2_bagfile_information']['topics_with_message_count']}
    assert counts == {'/header': 5, '/latched': 1}
    with AnyReader([tmp_path / 'bag'], default_typestore=TYPESTORE) as reader:
        assert reader.message_count == 6
        assert {c.topic: c.msgcount for c in reader.connections} == counts
