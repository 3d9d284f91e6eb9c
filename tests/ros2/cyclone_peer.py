"""A DDS peer nobody on this project wrote: Eclipse Cyclone DDS (PyPI cyclonedds) talking to a
served `back` machine with ROS 2 type names (robots.md §8.6, §10 tests 61 and 62).

usage: cyclone_peer.py DOMAIN MACHINE
Prints one JSON object per line: {"pose": [...]} (the first pose heard), {"console": "..."},
{"moved": [...]} (the pose once it reached the move_to target), {"error": "..."}. Exits 0 when
every step passed, 1 otherwise. Must run with the loopback CYCLONEDDS_URI of §8.6.
"""

import json
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
import cyclonedds.idl.types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
@final
class String_(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@dataclass
@final
class Point_(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
@final
class Quaternion_(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
@final
class Pose_(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point_
    orientation: Quaternion_


def say(**kv):
    print(json.dumps(kv), flush=True)


def samples(reader):
    """Samples with fields; Cyclone hands out InvalidSample at shutdown and disposal."""
    return [s for s in reader.take(N=100) if hasattr(s, "data") or hasattr(s, "position")]


def as_list(p):
    return [p.position.x, p.position.y, p.position.z,
            p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]


def main():
    domain, machine = int(sys.argv[1]), sys.argv[2]
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)), Policy.History.KeepLast(10))
    dp = DomainParticipant(domain)
    topic = lambda leaf, ty: Topic(dp, f"rt/back/{machine}/{leaf}", ty, qos=qos)
    program = DataWriter(dp, topic("program", String_), qos=qos)
    move_to = DataWriter(dp, topic("move_to", Pose_), qos=qos)
    console = DataReader(dp, topic("console", String_), qos=qos)
    pose = DataReader(dp, topic("pose", Pose_), qos=qos)

    # 1. The machine's pose (home) arrives: discovery works both ways.
    end = time.time() + 20
    first = None
    while first is None and time.time() < end:
        got = samples(pose)
        first = got[0] if got else None
        time.sleep(0.02)
    if first is None:
        say(error="no pose within 20 s")
        return 1
    say(pose=as_list(first))

    # 2. A program runs and its console line comes back.
    while not program.get_matched_subscriptions() and time.time() < end:
        time.sleep(0.02)
    program.write(String_(data='0.02 setGridSize xUp "hello from cyclone" print'))
    end = time.time() + 10
    heard = False
    while not heard and time.time() < end:
        for s in samples(console):
            say(console=s.data)
            heard |= s.data == "hello from cyclone"
        time.sleep(0.02)
    if not heard:
        say(error="no console line within 10 s")
        return 1

    # 3. A move_to 2 cm from home (in y) becomes the target; the arm reaches it.
    goal = as_list(first)
    goal[1] += 0.02
    while not move_to.get_matched_subscriptions() and time.time() < end:
        time.sleep(0.02)
    move_to.write(Pose_(position=Point_(*goal[:3]), orientation=Quaternion_(*goal[3:])))
    end = time.time() + 15
    while time.time() < end:
        for s in samples(pose):
            p = as_list(s)
            # The xUp of step 2 moved x by 0.02 first, and move_to replaced the whole target.
            if all(abs(a - b) < 1e-4 for a, b in zip(p, goal)):
                say(moved=p)
                return 0
        time.sleep(0.02)
    say(error="the pose never reached the move_to target")
    return 1


if __name__ == "__main__":
    sys.exit(main())
