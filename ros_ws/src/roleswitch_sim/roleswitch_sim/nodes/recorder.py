"""recorder: write topics to an MCAP file (ROS 2 profile, CDR messages, ros2msg schemas),
readable by mcap-ros2-support, Foxglove and `ros2 bag` (rosbag2's mcap storage).

Parameters: output (file path), topics (prefixes to record; [] = every topic),
image_rate [Hz] (camera images are kept at most this often per topic: 230 kB each).
Topics appearing later are picked up (the graph is scanned every second). The file is
written beside its final name and renamed into place when the recorder stops.
"""
from __future__ import annotations

import os
import re
import time
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from mcap.writer import CompressionType, Writer
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from roleswitch_robot.ros.spin import param_descriptor, positive_param, run_node, typed_param

BUILTIN = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
           "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


def _msg_text(full_type: str) -> str:
    pkg, _, name = full_type.split("/")
    try:
        return (Path(get_package_share_directory(pkg)) / "msg" / f"{name}.msg").read_text()
    except (PackageNotFoundError, OSError) as e:
        raise ValueError(f"no message definition for {full_type}: {e}") from None


def message_definition(full_type: str) -> str:
    """The ros2msg schema text: the type's .msg, then every nested type's under 'MSG: pkg/Type'."""
    main_text = _msg_text(full_type)
    parts, seen, todo = [main_text], {full_type}, [(full_type, main_text)]
    while todo:
        t, text = todo.pop(0)
        pkg = t.split("/")[0]
        for line in text.splitlines():
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            ftype, *rest = line.split()
            if not rest or "=" in rest[0] or "=" in ftype:
                continue                                  # a constant
            base = re.sub(r"\[.*\]$", "", ftype)
            base = re.sub(r"<=\d+$", "", base)
            if base in BUILTIN:
                continue
            dep = f"{pkg}/msg/{base}" if "/" not in base else (base if base.count("/") == 2 else
                                                                  base.replace("/", "/msg/"))
            if dep not in seen:
                seen.add(dep)
                dep_text = _msg_text(dep)
                parts.append(f"{SEPARATOR}\nMSG: {dep.replace('/msg/', '/')}\n{dep_text}")
                todo.append((dep, dep_text))
    return "\n".join(parts)


def get_message(full_type: str):
    """'pkg/msg/Type' -> the Python message class."""
    import importlib
    pkg, sub, name = full_type.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)


class Recorder(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        d = param_descriptor
        self.declare_parameter("output", "recording.mcap", d(description="MCAP file to write"))
        self.declare_parameter("topics", [""], d(description="topic prefixes to record ([''] = all)"))
        self.declare_parameter("image_rate", 2.0, d(description="[Hz] at most this many images per topic"))
        self.path = Path(typed_param(self, "output", str))
        self.prefixes = [p for p in typed_param(self, "topics", list) if p]
        self.image_period = 1.0 / positive_param(self, "image_rate")
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.file = open(self.tmp, "wb")
        except OSError as e:
            raise SystemExit(f"recorder: parameter output: cannot write {str(self.path)!r}: {e.strerror}") from None
        self.writer = Writer(self.file, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="roleswitch recorder")
        self.channels: dict[str, int] = {}
        self.last_image: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.create_timer(1.0, self._scan)
        self._scan()

    def _scan(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.channels or not types or topic.startswith("/rosout") or topic.startswith("/parameter_"):
                continue
            if self.prefixes and not any(topic.startswith(p) for p in self.prefixes):
                continue
            t = types[0]
            try:
                schema = self.writer.register_schema(t, "ros2msg", message_definition(t).encode())
                msg_type = get_message(t)
            except (ValueError, AttributeError, ModuleNotFoundError) as e:
                self.get_logger().warning(f"not recording {topic}: {e}")
                self.channels[topic] = -1
                continue
            self.channels[topic] = self.writer.register_channel(topic, "cdr", schema)
            qos = qos_profile_sensor_data if ("image" in topic or "sonar" in topic or "camera" in topic) else 10
            if topic == "/tf_static":       # latched: a recorder that starts late still gets it
                qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self.create_subscription(msg_type, topic, lambda data, tp=topic: self._write(tp, data), qos, raw=True)

    def _write(self, topic: str, data: bytes) -> None:
        now = time.monotonic()
        if topic.endswith("image_raw"):
            if now - self.last_image.get(topic, -1e9) < self.image_period:
                return
            self.last_image[topic] = now
        ns = time.time_ns()
        self.writer.add_message(self.channels[topic], log_time=ns, data=data, publish_time=ns,
                                sequence=self.counts.get(topic, 0))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def on_shutdown(self) -> None:
        self.writer.finish()
        self.file.close()
        os.replace(self.tmp, self.path)
        total = sum(self.counts.values())
        self.get_logger().info(f"wrote {self.path}: {total} messages on {len(self.counts)} topics")


def main(args: list[str] | None = None) -> None:
    run_node(Recorder, args)


if __name__ == "__main__":
    main()
