"""rosbag2 MCAP bags: round trips through rosbags and mcap, damaged bags, repair."""

import os
import signal
import subprocess
import sys
import time

from hesa_rig_pkg.core.bags import BagError, BagWriter, open_bag, qos_profile, repair_bag, \
    typestore
import pytest
import yaml

TOPIC = '/hesa/rig/samples'
TYPE = 'hesa_msgs/msg/RigSample'


def rig_sample(i, t_ns):
    store = typestore()
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    RigSample = store.types[TYPE]
    return RigSample(header=Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                   frame_id='test_rig'),
                     run_id=7, displacement_m=1e-3 * i, force_n=10.0 * i, load_voltage_v=0.5,
                     load_current_a=0.1, pressures_present=0, pressure_hpa_pa=0.0,
                     pressure_lpa_pa=0.0, pressure_cap_pa=0.0, pressure_rod_pa=0.0)


def write_bag(path, n=500):
    with BagWriter(path) as bag:
        bag.add_topic(TOPIC, TYPE, [qos_profile('reliable', 'volatile', 1000)])
        for i in range(n):
            t_ns = 1_000_000_000 + i * 1_000_000
            bag.write_message(TOPIC, t_ns, rig_sample(i, t_ns))
    return path


def test_round_trip_through_rosbags(tmp_path):
    path = write_bag(tmp_path / 'run')
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == 500
    (topic,) = meta['topics_with_message_count']
    assert topic['topic_metadata']['serialization_format'] == 'cdr'
    assert topic['topic_metadata']['offered_qos_profiles'][0]['depth'] == 1000
    with open_bag(path) as bag:
        assert bag.topics[TOPIC].count == 500
        msgs = list(bag.messages([TOPIC]))
        assert [m.timestamp_ns for m in msgs] == sorted(m.timestamp_ns for m in msgs)
        decoded = [bag.decode(m) for m in msgs]
    assert [d.force_n for d in decoded] == [10.0 * i for i in range(500)]
    assert decoded[3].header.frame_id == 'test_rig'


def test_round_trip_through_mcap_reader(tmp_path):
    from mcap.reader import make_reader
    path = write_bag(tmp_path / 'run')
    (mcap_file,) = path.glob('*.mcap')
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schema = next(iter(summary.schemas.values()))
        assert schema.name == TYPE and schema.encoding == 'ros2msg'
        assert 'float64 force_n' in schema.data.decode()
        channel = next(iter(summary.channels.values()))
        assert channel.message_encoding == 'cdr'
        assert 'offered_qos_profiles' in channel.metadata
        n = sum(1 for _ in reader.iter_messages())
    assert n == 500


def test_a_bag_is_never_overwritten(tmp_path):
    path = write_bag(tmp_path / 'run')
    with pytest.raises(BagError, match='never overwritten'):
        BagWriter(path)


def test_missing_and_non_bag_paths_are_refused(tmp_path):
    with pytest.raises(BagError, match='does not exist'):
        open_bag(tmp_path / 'nothing')
    (tmp_path / 'folder').mkdir()
    with pytest.raises(BagError, match='no metadata.yaml'):
        open_bag(tmp_path / 'folder')
    # what --repair is given: each refusal says what is wrong with the path
    (tmp_path / 'file.mcap').write_bytes(b'')
    for path, reason in (('nothing', 'nothing does not exist'),
                         ('file.mcap', 'is a file, not a bag folder'),
                         ('folder', 'has no .mcap file to repair')):
        with pytest.raises(BagError, match=reason):
            repair_bag(tmp_path / path)
    complete = write_bag(tmp_path / 'complete', n=10)
    with pytest.raises(BagError, match='is complete; nothing to repair'):
        repair_bag(complete)


def test_corrupt_mcap_gives_a_clear_error(tmp_path):
    path = write_bag(tmp_path / 'run', n=3000)
    (mcap_file,) = path.glob('*.mcap')
    data = bytearray(mcap_file.read_bytes())
    mcap_file.write_bytes(bytes(data[:len(data) // 2]))  # truncated: footer and summary gone
    with pytest.raises(BagError):
        with open_bag(path) as bag:
            list(bag.messages())


def test_a_damaged_metadata_file_is_refused_in_one_line(tmp_path):
    path = write_bag(tmp_path / 'run', n=10)
    (path / 'metadata.yaml').write_text('rosbag2_bagfile_information: [\n')
    with pytest.raises(BagError) as refused:
        with open_bag(path):
            pass
    text = str(refused.value)
    assert '\n' not in text, text     # ruamel's message, wrapped by rosbags, has a caret line
    assert text.startswith('%s cannot be read: metadata.yaml: not valid YAML: line 2, '
                           'column 1: ' % path), text


KILLED_WRITER = '''
import sys, time
from hesa_rig_pkg.core.bags import BagWriter, qos_profile
sys.path.insert(0, sys.argv[2])
from test_bags import rig_sample, TOPIC, TYPE
bag = BagWriter(sys.argv[1], flush_interval_s=0.05).start()
bag.add_topic(TOPIC, TYPE, [qos_profile()])
i = 0
while True:
    t_ns = 1_000_000_000 + i * 1_000_000
    bag.write_message(TOPIC, t_ns, rig_sample(i, t_ns))
    i += 1
    if i % 200 == 0:
        print(i, flush=True)
        time.sleep(0.06)
'''


def test_killed_writer_leaves_a_refused_bag_that_repairs(tmp_path):
    path = tmp_path / 'killed'
    proc = subprocess.Popen([sys.executable, '-c', KILLED_WRITER, str(path),
                             os.path.dirname(__file__)], stdout=subprocess.PIPE, text=True)
    written = 0
    deadline = time.monotonic() + 60
    while written < 2000 and time.monotonic() < deadline:
        written = int(proc.stdout.readline())
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with pytest.raises(BagError, match='incomplete.*hesa record --repair'):
        open_bag(path)
    recovered = repair_bag(path)
    assert recovered >= written - 200  # all but the last unflushed chunk
    with open_bag(path) as bag:
        msgs = list(bag.messages())
        assert len(msgs) == recovered
        forces = [bag.decode(m).force_n for m in msgs]
    assert forces == [10.0 * i for i in range(recovered)]
    assert (tmp_path / 'killed.damaged').is_dir()
