"""
rosbag2 bags (MCAP storage, metadata version 9) without rosbag2_py: write, read, check, repair.

``rosbag2_py`` is not installable here, so the project writes and reads bags with ``rosbags``
(pure Python): a bag is a directory holding ``metadata.yaml`` (rosbag2 version 9) and one
``.mcap`` file whose channels carry ``ros2msg`` schemas, ``cdr`` encoding and
``offered_qos_profiles``, so ``ros2 bag play``/``info`` on a Jazzy machine with ``hesa_msgs``
read it as their own. ``mcap``'s reader and ``rosbags``' ``AnyReader`` read it too.

Messages go in and out as raw CDR bytes (what a ROS subscription with ``raw=True`` takes and
``publish(bytes)`` sends), so recording and replay never decode a message. Decoding, for
analysis, uses a typestore that knows ``hesa_msgs`` (:func:`typestore`).

Crash safety: ``metadata.yaml`` is written last, on close. A bag directory without it was
left by a recorder that did not close (killed, power cut): :func:`open_bag` refuses it with a
clear :class:`BagError`, and :func:`repair_bag` recovers every message of the complete MCAP
chunks (the writer closes a chunk and flushes at least every ``flush_interval_s``, so at most
that much is lost).
"""

from dataclasses import dataclass
import os
from pathlib import Path
import shutil
import time

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, \
    QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

#: rosbag2 metadata version written (Jazzy's).
BAG_VERSION = 9
#: Where hesa_msgs' message definitions live in a source checkout (fallback to the install).
_SOURCE_MSG_DIR = Path(__file__).resolve().parents[3] / 'hesa_msgs' / 'msg'


class BagError(ValueError):
    """A bag cannot be written or read; the message says which file and why."""


def _msg_dir():
    """Return the folder of hesa_msgs' .msg files (installed share/ first, else the source)."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        candidate = Path(prefix, 'share', 'hesa_msgs', 'msg') if prefix else None
        if candidate is not None and candidate.is_dir():
            return candidate
    if _SOURCE_MSG_DIR.is_dir():
        return _SOURCE_MSG_DIR
    raise BagError('hesa_msgs message definitions not found (AMENT_PREFIX_PATH or %s)'
                   % _SOURCE_MSG_DIR)


_TYPESTORE = None


def typestore():
    """Return a rosbags typestore of ROS 2 Jazzy's common types plus every hesa_msgs message."""
    global _TYPESTORE
    if _TYPESTORE is None:
        store = get_typestore(Stores.ROS2_JAZZY)
        types = {}
        for path in sorted(_msg_dir().glob('*.msg')):
            types.update(get_types_from_msg(path.read_text(encoding='utf-8'),
                                            'hesa_msgs/msg/%s' % path.stem))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


_INFINITE = QosTime(sec=9223372036, nsec=854775807)  # rosbag2's "infinite" duration


def qos_profile(reliability='reliable', durability='volatile', depth=10):
    """
    Return an offered QoS profile for a bag's topic (rosbags' Qos).

    ``reliability`` 'reliable' or 'best_effort', ``durability`` 'volatile' or
    'transient_local'; history keep-last ``depth``. ``ros2 bag play`` offers these again.
    """
    rel = {'reliable': QosReliability.RELIABLE, 'best_effort': QosReliability.BEST_EFFORT}
    dur = {'volatile': QosDurability.VOLATILE, 'transient_local': QosDurability.TRANSIENT_LOCAL}
    if reliability not in rel or durability not in dur:
        raise BagError('unknown QoS %r / %r' % (reliability, durability))
    return Qos(history=QosHistory.KEEP_LAST, depth=int(depth), reliability=rel[reliability],
               durability=dur[durability], deadline=_INFINITE, lifespan=_INFINITE,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=_INFINITE,
               avoid_ros_namespace_conventions=False)


class BagWriter:
    """
    Write a rosbag2 MCAP bag: ``with BagWriter(path) as bag: bag.write(topic, t_ns, cdr)``.

    ``path`` must not exist (a bag is never overwritten). Topics are added with
    :meth:`add_topic` before their first message. The bag is complete (``metadata.yaml``
    written) when the ``with`` block ends, also on an exception inside it.
    """

    def __init__(self, path, flush_interval_s=1.0):
        self.path = Path(path)
        if self.path.exists():
            raise BagError('%s exists already: a bag is never overwritten' % self.path)
        if not self.path.parent.is_dir():
            raise BagError('folder %s does not exist' % self.path.parent)
        if not os.access(self.path.parent, os.W_OK):
            raise BagError('folder %s is not writable' % self.path.parent)
        self.flush_interval_s = float(flush_interval_s)
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._connections = {}
        self._last_flush = time.monotonic()
        self.count = 0

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

    def start(self):
        """Create the bag directory and its MCAP file (``with`` does this)."""
        try:
            self._writer.open()
        except OSError as err:
            raise BagError('cannot create %s: %s' % (self.path, err)) from err
        return self

    def add_topic(self, topic, type_name, qos_profiles=()):
        """Declare ``topic`` of ``type_name`` ('hesa_msgs/msg/RigSample') with its offered QoS."""
        if topic in self._connections:
            return
        try:
            self._connections[topic] = self._writer.add_connection(
                topic, type_name, typestore=typestore(), serialization_format='cdr',
                offered_qos_profiles=list(qos_profiles))
        except KeyError as err:
            raise BagError('unknown message type %s for %s' % (type_name, topic)) from err

    @property
    def topics(self):
        return tuple(self._connections)

    def write(self, topic, timestamp_ns, cdr):
        """Write one serialized (CDR) message of a declared topic at ``timestamp_ns``."""
        connection = self._connections.get(topic)
        if connection is None:
            raise BagError('topic %s was not added to %s' % (topic, self.path))
        self._writer.write(connection, int(timestamp_ns), bytes(cdr))
        self.count += 1
        now = time.monotonic()
        if now - self._last_flush >= self.flush_interval_s:
            self.flush()
            self._last_flush = now

    def write_message(self, topic, timestamp_ns, message):
        """Serialize a typestore message object (see :func:`typestore`) and write it."""
        type_name = self._connections[topic].msgtype
        self.write(topic, timestamp_ns, typestore().serialize_cdr(message, type_name))

    def flush(self):
        """Close the pending MCAP chunk and flush it to disk (what a crash can no longer lose)."""
        storage = self._writer.storage
        if storage is not None and storage.chunk.bio.tell():
            storage.close_chunk()
        if storage is not None:
            storage.bio.flush()
            os.fsync(storage.bio.fileno())

    def close(self):
        """Finish the MCAP file and write metadata.yaml (the bag is then complete)."""
        if self._writer.storage is not None:
            self._writer.close()


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    name: str
    type_name: str
    count: int
    offered_qos_profiles: tuple


@dataclass(frozen=True)
class Message:
    """One raw message of a bag."""

    topic: str
    type_name: str
    timestamp_ns: int
    cdr: bytes


class Bag:
    """
    A complete rosbag2 bag opened for reading (:func:`open_bag`).

    ``messages(topics)`` yields raw :class:`Message` in time order; ``decode(message)`` turns
    one into a typestore object (fields as in the .msg, e.g. ``msg.header.stamp.sec``).
    """

    def __init__(self, path):
        from rosbags.highlevel import AnyReader
        self.path = Path(path)
        self._reader = AnyReader([self.path], default_typestore=typestore())

    def __enter__(self):
        try:
            self._reader.open()
        except Exception as err:  # rosbags raises several types for damaged files
            raise BagError('%s cannot be read: %s' % (self.path, _damage_reason(err))) from err
        return self

    def __exit__(self, *exc):
        self._reader.close()

    @property
    def topics(self):
        """Return {name: TopicInfo}."""
        out = {}
        for c in self._reader.connections:
            qos = tuple(getattr(c.ext, 'offered_qos_profiles', ()) or ())
            prev = out.get(c.topic)
            out[c.topic] = TopicInfo(c.topic, c.msgtype, c.msgcount + (prev.count if prev else 0),
                                     qos)
        return out

    @property
    def start_ns(self):
        return self._reader.start_time

    @property
    def end_ns(self):
        return self._reader.end_time

    @property
    def message_count(self):
        return self._reader.message_count

    def messages(self, topics=None):
        """Yield the raw messages of ``topics`` (default all) in time order."""
        wanted = set(topics) if topics else None
        connections = [c for c in self._reader.connections
                       if wanted is None or c.topic in wanted]
        if wanted and not connections:
            raise BagError('%s has none of the topics %s (it has: %s)'
                           % (self.path, ', '.join(sorted(wanted)),
                              ', '.join(sorted(self.topics))))
        try:
            for c, t_ns, raw in self._reader.messages(connections=connections):
                yield Message(c.topic, c.msgtype, t_ns, bytes(raw))
        except Exception as err:
            raise BagError('%s is damaged: %s' % (self.path, err)) from err

    def decode(self, message):
        """Return the typestore object of a raw message."""
        try:
            return self._reader.deserialize(message.cdr, message.type_name)
        except Exception as err:
            raise BagError('%s: a %s message on %s cannot be decoded: %s'
                           % (self.path, message.type_name, message.topic, err)) from err


def _damage_reason(err):
    """Return why rosbags could not open a bag, in one line (metadata.yaml named if it is it)."""
    from hesa_twin_pkg.core.paths import marked_yaml_error, yaml_error_reason
    reason = yaml_error_reason(err)     # one line, whatever rosbags raised
    return 'metadata.yaml: ' + reason if marked_yaml_error(err) is not None else reason


def check_bag(path):
    """Raise BagError with the reason when ``path`` is not a complete rosbag2 MCAP bag."""
    path = Path(path)
    if not path.exists():
        raise BagError('%s does not exist' % path)
    if path.is_file() and path.suffix == '.mcap' and (path.parent / 'metadata.yaml').exists():
        path = path.parent
    if not path.is_dir():
        raise BagError('%s is not a bag directory (a rosbag2 bag is a folder holding '
                       'metadata.yaml and the .mcap file)' % path)
    if not (path / 'metadata.yaml').exists():
        mcaps = sorted(path.glob('*.mcap'))
        if mcaps:
            raise BagError('%s is incomplete: it has %s but no metadata.yaml, so its recorder '
                           'stopped before closing it; recover the messages written before '
                           'with: hesa record --repair %s' % (path, mcaps[0].name, path))
        raise BagError('%s has no metadata.yaml: not a rosbag2 bag' % path)
    return path


def open_bag(path):
    """Open a complete bag for reading (use as a context manager); clear BagError otherwise."""
    return Bag(check_bag(path))


def repair_bag(path):
    """
    Recover an incomplete bag (no metadata.yaml): keep every complete message, finish the bag.

    The damaged MCAP is read as a stream up to its first broken record; the recovered bag
    replaces the folder only once it is complete (the original is kept as ``<path>.damaged``).
    Returns the number of messages recovered.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message as McapMessage, Schema
    from mcap.stream_reader import StreamReader
    path = Path(path)
    if not path.is_dir():
        raise BagError('%s %s' % (path, 'is a file, not a bag folder' if path.exists()
                                  else 'does not exist'))
    if (path / 'metadata.yaml').exists():
        raise BagError('%s is complete; nothing to repair' % path)
    mcaps = sorted(path.glob('*.mcap'))
    if not mcaps:
        raise BagError('%s has no .mcap file to repair' % path)
    schemas, channels, messages = {}, {}, []
    with open(mcaps[0], 'rb') as stream:
        try:
            for record in StreamReader(stream, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, McapMessage):
                    messages.append(record)
        except (McapError, EOFError, ValueError, OSError, AssertionError):
            pass  # the truncated tail: everything before it is kept
    tmp = path.with_name(path.name + '.repairing')
    if tmp.exists():
        shutil.rmtree(tmp)
    with BagWriter(tmp) as bag:
        for ch in channels.values():
            schema = schemas.get(ch.schema_id)
            if schema is None:
                continue
            bag.add_topic(ch.topic, schema.name, _qos_from_metadata(ch.metadata))
        for m in messages:
            ch = channels.get(m.channel_id)
            if ch is not None and ch.topic in bag.topics:
                bag.write(ch.topic, m.log_time, m.data)
        count = bag.count
    path.rename(path.with_name(path.name + '.damaged'))
    move_bag(tmp, path)
    return count


def move_bag(src, dst):
    """
    Move a complete bag written at ``src`` (a temporary name) to ``dst``.

    Its MCAP file is renamed after the final folder, as rosbag2 names it, and metadata.yaml
    follows; the folder is renamed last, so ``dst`` appears complete or not at all.
    """
    src, dst = Path(src), Path(dst)
    mcap = src / (src.name + '.mcap')
    if mcap.exists():
        mcap.rename(src / (dst.name + '.mcap'))
        meta = src / 'metadata.yaml'
        meta.write_text(meta.read_text(encoding='utf-8').replace(
            src.name + '.mcap', dst.name + '.mcap'), encoding='utf-8')
    src.rename(dst)
    return dst


def _qos_from_metadata(metadata):
    """Offered QoS profiles of an MCAP channel's metadata (rosbag2 writes them as YAML)."""
    from rosbags.rosbag2.metadata import parse_qos
    text = metadata.get('offered_qos_profiles', '') if metadata else ''
    if not text:
        return ()
    try:
        return tuple(parse_qos(text))
    except Exception:  # unreadable profiles: record the topic without them
        return ()
