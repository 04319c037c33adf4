"""Peer for the bag tests: rosbags (PyPI) reads Sunlit's bags and writes bags for Sunlit to read.

  python rosbags_peer.py dump BAG          one JSON line per message (images with their data in hex)
  python rosbags_peer.py write ROS1.bag ROS2_DIR   a ROS 1 bag and a ROS 2 MCAP bag (folder) of known content
  python rosbags_peer.py cdr TYPE FILE     one CDR message deserialised (JSON), and whether rosbags serialises
                                           it back to the same bytes
"""
import json
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

TS2 = get_typestore(Stores.ROS2_HUMBLE)
TS1 = get_typestore(Stores.ROS1_NOETIC)


def dump(path):
    with AnyReader([Path(path)], default_typestore=TS2) as r:
        for conn, t, raw in r.messages():
            m = r.deserialize(raw, conn.msgtype)
            out = {"topic": conn.topic, "type": conn.msgtype, "log_time": t}
            if hasattr(m, "header"):
                out["stamp"] = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                out["frame_id"] = m.header.frame_id
            if conn.msgtype == "sensor_msgs/msg/Image":
                out.update(width=m.width, height=m.height, encoding=m.encoding, step=m.step,
                           data=bytes(m.data).hex())
            elif conn.msgtype == "sensor_msgs/msg/CameraInfo":
                k = getattr(m, "k", None)
                if k is None:
                    k = m.K
                out.update(width=m.width, height=m.height, k=[float(v) for v in k])
            elif conn.msgtype == "tf2_msgs/msg/TFMessage":
                out["transforms"] = [
                    {"parent": x.header.frame_id, "child": x.child_frame_id,
                     "t": [x.transform.translation.x, x.transform.translation.y, x.transform.translation.z],
                     "q": [x.transform.rotation.x, x.transform.rotation.y, x.transform.rotation.z,
                           x.transform.rotation.w]}
                    for x in m.transforms]
            print(json.dumps(out))


def messages(ts):
    """Known content: 4 frames of 6x4 depth (16UC1), IR (mono16, big-endian), colour (bgr8, 5x3) + CameraInfo."""
    Image = ts.types["sensor_msgs/msg/Image"]
    Info = ts.types["sensor_msgs/msg/CameraInfo"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Roi = ts.types["sensor_msgs/msg/RegionOfInterest"]
    ros1 = ts is TS1
    out = []
    for k in range(4):
        t = 2_000_000_000 + k * 33_000_000
        def hdr(frame):
            kw = dict(stamp=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000), frame_id=frame)
            if ros1:
                kw["seq"] = k
            return Header(**kw)
        depth = np.array([[1000 + 100 * k + 10 * y + x for x in range(6)] for y in range(4)], dtype="<u2")
        ir = np.array([[50000 + k + 7 * y + x for x in range(6)] for y in range(4)], dtype=">u2")
        bgr = np.array([[[x, y, k] for x in range(5)] for y in range(3)], dtype=np.uint8)
        out.append((t, "/kinect2/sd/image_depth_rect", "sensor_msgs/msg/Image",
                    Image(header=hdr("ir"), height=4, width=6, encoding="16UC1", is_bigendian=0, step=12,
                          data=np.frombuffer(depth.tobytes(), dtype=np.uint8))))
        out.append((t, "/kinect2/sd/image_ir_rect", "sensor_msgs/msg/Image",
                    Image(header=hdr("ir"), height=4, width=6, encoding="mono16", is_bigendian=1, step=12,
                          data=np.frombuffer(ir.tobytes(), dtype=np.uint8))))
        out.append((t, "/kinect2/hd/image_color", "sensor_msgs/msg/Image",
                    Image(header=hdr("ir"), height=3, width=5, encoding="bgr8", is_bigendian=0, step=15,
                          data=np.frombuffer(bgr.tobytes(), dtype=np.uint8))))
        kk = np.array([5.0, 0, 3.0, 0, 5.0, 2.0, 0, 0, 1], dtype=np.float64)
        info = dict(header=hdr("ir"), height=4, width=6, distortion_model="plumb_bob",
                    binning_x=0, binning_y=0,
                    roi=Roi(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
        mats = dict(d=np.array([0.1, 0.0, 0.0, 0.0, 0.0]), k=kk, r=np.eye(3).flatten(),
                    p=np.array([5.0, 0, 3.0, 0, 0, 5.0, 2.0, 0, 0, 0, 1, 0]))
        info.update({(n.upper() if ros1 else n): v for n, v in mats.items()})
        out.append((t, "/kinect2/sd/camera_info", "sensor_msgs/msg/CameraInfo", Info(**info)))
    return out


def write(ros1_path, ros2_dir):
    from rosbags.rosbag1 import Writer as W1
    from rosbags.rosbag2 import StoragePlugin, Writer as W2
    with W1(Path(ros1_path)) as w:
        conns = {}
        for t, topic, ty, m in messages(TS1):
            ros1_ty = ty
            if topic not in conns:
                conns[topic] = w.add_connection(topic, ros1_ty, typestore=TS1)
            w.write(conns[topic], t, TS1.serialize_ros1(m, ros1_ty))
    with W2(Path(ros2_dir), version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for t, topic, ty, m in messages(TS2):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, ty, typestore=TS2)
            w.write(conns[topic], t, TS2.serialize_cdr(m, ty))


def cdr(ty, path):
    raw = Path(path).read_bytes()
    m = TS2.deserialize_cdr(raw, ty)
    out = {"same_bytes": bytes(TS2.serialize_cdr(m, ty)) == raw, "frame_id": m.header.frame_id}
    if ty == "sensor_msgs/msg/PointCloud2":
        out.update(height=m.height, width=m.width, point_step=m.point_step, row_step=m.row_step,
                   is_dense=bool(m.is_dense), is_bigendian=bool(m.is_bigendian),
                   fields=[[f.name, f.offset, f.datatype, f.count] for f in m.fields])
        # the points as numpy reads them: x y z float32, rgb as the uint32 under the float
        dt = np.dtype({"names": ["x", "y", "z", "rgb"], "formats": ["<f4", "<f4", "<f4", "<u4"],
                       "offsets": [0, 4, 8, 12], "itemsize": m.point_step})
        pts = np.frombuffer(bytes(m.data), dtype=dt)
        out["points"] = [[float(p["x"]), float(p["y"]), float(p["z"]), int(p["rgb"])] for p in pts]
    print(json.dumps(out))


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2])
    elif sys.argv[1] == "cdr":
        cdr(sys.argv[2], sys.argv[3])
    else:
        write(sys.argv[2], sys.argv[3])
