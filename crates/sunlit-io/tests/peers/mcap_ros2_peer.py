"""Peer for the rosbag2 tests: the `mcap` package (PyPI, Foxglove's reference reader) and `mcap-ros2-support`
decode Sunlit's MCAP files from their embedded `ros2msg` schemas alone; rosbags opens a bag folder through its
metadata.yaml.

  python mcap_ros2_peer.py mcap FILE.mcap      validate (CRCs, summary, profile, encodings), then one JSON line per
                                               message decoded from the embedded schema (byte arrays: length + CRC-32)
  python mcap_ros2_peer.py rosbag2 FOLDER      metadata.yaml as rosbags reads it, and every message decoded (JSON)
"""
import json
import sys
import zlib
from pathlib import Path

from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer, Header, Message, Schema, Channel
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory




def plain(v):
    """A decoded ROS message (mcap_ros2 dynamic classes or rosbags dataclasses) as JSON values, field by field."""
    if isinstance(v, (bytes, bytearray, memoryview)):
        b = bytes(v)
        return {"len": len(b), "crc32": zlib.crc32(b)}
    if hasattr(v, "tolist") and hasattr(v, "dtype"):  # numpy (rosbags)
        if v.dtype.kind == "u" and v.dtype.itemsize == 1:
            return plain(v.tobytes())
        return v.tolist()
    if isinstance(v, (list, tuple)):
        if v and all(isinstance(x, int) for x in v) and len(v) > 64:
            return plain(bytes(v))
        return [plain(x) for x in v]
    if hasattr(v, "__slots__") and not isinstance(v, (int, float, str)):
        return {k: plain(getattr(v, k)) for k in v.__slots__ if not k.startswith("_")}
    if hasattr(v, "__dataclass_fields__"):
        return {k: plain(getattr(v, k)) for k in v.__dataclass_fields__ if not k.startswith("_")}
    return v


def check_mcap(path):
    kinds = {}
    with open(path, "rb") as f:
        # every record, with chunk and data-section CRCs checked
        for rec in StreamReader(f, validate_crcs=True, emit_chunks=False).records:
            kinds[type(rec).__name__] = kinds.get(type(rec).__name__, 0) + 1
            if isinstance(rec, Header):
                assert rec.profile == "ros2", rec.profile
            if isinstance(rec, Schema):
                assert rec.encoding == "ros2msg", rec.encoding
            if isinstance(rec, Channel):
                assert rec.message_encoding == "cdr", rec.message_encoding
    for k in ("Header", "Footer", "DataEnd", "Schema", "Channel", "Message"):
        assert kinds.get(k), f"no {k} record"
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        s = r.get_summary()
        assert s is not None and s.statistics is not None, "no summary / statistics"
        n = 0
        for schema, channel, message, decoded in r.iter_decoded_messages():
            n += 1
            print(json.dumps({"topic": channel.topic, "type": schema.name, "log_time": message.log_time,
                              "sequence": message.sequence, "msg": plain(decoded)}))
        assert n == s.statistics.message_count, (n, s.statistics.message_count)
        counts = {s.channels[c].topic: k for c, k in s.statistics.channel_message_counts.items()}
        print(json.dumps({"summary": {"messages": n, "channels": counts, "records": kinds}}))


def check_rosbag2(folder):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from ruamel.yaml import YAML

    ts = get_typestore(Stores.ROS2_HUMBLE)
    info = YAML(typ="safe").load((Path(folder) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with Reader(Path(folder)) as r:
        meta = {"message_count": r.message_count, "duration": r.duration, "start_time": r.start_time,
                "end_time": r.end_time, "storage": info["storage_identifier"], "version": info["version"],
                "files": info["relative_file_paths"],
                "topics": {c.topic: {"type": c.msgtype, "count": c.msgcount,
                                     "qos": str(c.ext.offered_qos_profiles)} for c in r.connections}}
        print(json.dumps({"metadata": meta}))
        for conn, t, raw in r.messages():
            m = ts.deserialize_cdr(raw, conn.msgtype)
            print(json.dumps({"topic": conn.topic, "type": conn.msgtype, "log_time": t, "msg": plain(m)}))


if __name__ == "__main__":
    {"mcap": check_mcap, "rosbag2": check_rosbag2}[sys.argv[1]](sys.argv[2])
