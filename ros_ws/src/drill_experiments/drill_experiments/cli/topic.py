"""drill_topic: `ros2 topic` list, info, echo, hz and pub for the drill graph, from the venv.

The type of a topic is the one its publishers announce, else the topic table's
(drill_experiments.live.topics), else the one the graph reports; the QoS a subscription asks
for is the table's profile for a topic of the table, else what the publishers offer, so a
latched topic (/drill/safety) gives its current sample at once, as with `ros2 topic echo`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from . import common
from .common import ToolError, absolute
from .messages import field_of, fill, interface_type, parse_values, to_plain, yaml_text

PROG = "drill_topic"


def table_qos(profile: str):
    """The QoS of one of the topic table's profiles (docs/graph.md, "Topics and services")."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    depth = {"stream": 1000, "spectra": 10, "latched": 1, "clock": 1}[profile]
    durability = DurabilityPolicy.TRANSIENT_LOCAL if profile == "latched" else DurabilityPolicy.VOLATILE
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


def offered_qos(node, topic: str):
    """A subscription QoS every publisher of `topic` can serve: reliable unless one is best
    effort, transient local only if all are."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    pubs = node.get_publishers_info_by_topic(topic)
    qos = QoSProfile(depth=10)
    if pubs and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    if any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in pubs):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    return qos


def resolve(node, topic: str, given_type: str | None, timeout: float | None):
    """(message class, QoS) for `topic`, waiting up to `timeout` s (5 s if None) for the graph
    to name its type when neither the caller nor the table does."""
    from ..live import topics as table
    entry = table.TOPICS.get(topic)
    name = given_type

    def publishers_type():
        types = {p.topic_type for p in node.get_publishers_info_by_topic(topic)}
        return types.pop() if len(types) == 1 else None

    if name is None:
        # Publishers first: ros2-client subscribes each Rust node to /clock as
        # builtin_interfaces/msg/Time, so the graph may list a second type beside the real one.
        common.spin_until(node, lambda: publishers_type() is not None, 1.0)
        name = publishers_type() or (entry.type if entry else None)
    if name is None:
        common.spin_until(node, lambda: topic in dict(node.get_topic_names_and_types()),
                          5.0 if timeout is None else timeout)
        graph = dict(node.get_topic_names_and_types())
        if topic not in graph:
            known = ", ".join(sorted(graph)) or "none"
            raise ToolError(f"cannot tell the type of {topic}: it is not in the topic table and the graph "
                            f"does not show it (topics seen: {known}); give the type after the topic, "
                            f"as in `{PROG} echo {topic} pkg/msg/Type`")
        name = graph[topic][0]
    qos = table_qos(entry.qos) if entry is not None else offered_qos(node, topic)
    return interface_type(name, "msg"), qos


# -- list ------------------------------------------------------------------------------------

def cmd_list(a, node) -> int:
    common.settle(node, a.timeout, quiet=a.spin_time)
    for name, types in sorted(node.get_topic_names_and_types()):
        print(f"{name} [{', '.join(types)}]" if a.show_types else name)
    return 0


# -- info ------------------------------------------------------------------------------------

def cmd_info(a, node) -> int:
    topic = absolute(a.topic)
    common.spin_until(node, lambda: topic in dict(node.get_topic_names_and_types()), a.timeout)
    types = dict(node.get_topic_names_and_types()).get(topic)
    if types is None:
        raise ToolError(f"no topic {topic} in the graph within {a.timeout:g} s (`{PROG} list` shows them)")
    common.settle(node, 5.0)  # every endpoint of it, not the first one seen
    pubs = node.get_publishers_info_by_topic(topic)
    subs = node.get_subscriptions_info_by_topic(topic)
    print(f"Type: {', '.join(dict(node.get_topic_names_and_types()).get(topic, types))}")
    for what, endpoints in (("Publisher", pubs), ("Subscription", subs)):
        print(f"{what} count: {len(endpoints)}")
        if a.verbose:
            for e in endpoints:
                q = e.qos_profile
                print(f"  {e.node_namespace.rstrip('/')}/{e.node_name} [{e.topic_type}] "
                      f"{q.reliability.name.lower()}, {q.durability.name.lower()}")
    return 0


# -- echo ------------------------------------------------------------------------------------

def cmd_echo(a, node) -> int:
    topic = absolute(a.topic)
    msg_type, qos = resolve(node, topic, a.type, a.timeout)
    if a.field:
        field_of(msg_type(), a.field)  # a bad --field fails before any waiting
    count = 1 if a.once else a.n
    got = [0]

    def on_msg(m):
        if count is not None and got[0] >= count:
            return  # a sample taken in the same spin as the last one wanted
        v = field_of(m, a.field) if a.field else m
        print(yaml_text(to_plain(v, no_arr=a.no_arr)))
        print("---", flush=True)
        got[0] += 1

    node.create_subscription(msg_type, topic, on_msg, qos)
    if not common.spin_until(node, lambda: got[0] > 0, a.timeout):
        raise ToolError(f"no message on {topic} within {a.timeout:g} s "
                        f"({node.count_publishers(topic)} publisher(s) seen)")
    common.spin_until(node, lambda: count is not None and got[0] >= count, None)
    return 0


# -- hz --------------------------------------------------------------------------------------

class Rate:
    """Arrival times of the last `window` messages and what `ros2 topic hz` says of them."""

    def __init__(self, window: int):
        self.window = window
        self.times: list[float] = []

    def add(self, t: float) -> None:
        self.times.append(t)
        del self.times[:-self.window - 1]

    def stats(self):
        """(rate [Hz], min, max, std dev of the periods [s], periods) or None before 2 arrivals."""
        d = [b - a for a, b in zip(self.times, self.times[1:])]
        if not d:
            return None
        mean = sum(d) / len(d)
        std = math.sqrt(sum((x - mean) ** 2 for x in d) / len(d))
        return (1.0 / mean if mean > 0 else math.inf), min(d), max(d), std, len(d)


def report(stats) -> str:
    rate, lo, hi, std, n = stats
    return f"average rate: {rate:.3f}\n\tmin: {lo:.3f}s max: {hi:.3f}s std dev: {std:.5f}s window: {n}"


def cmd_hz(a, node) -> int:
    topic = absolute(a.topic)
    msg_type, qos = resolve(node, topic, a.type, a.timeout)
    rate = Rate(a.window)
    # Raw: the arrival time is all that is measured, and decoding a 33 kB spectrum would only
    # add to the jitter.
    node.create_subscription(msg_type, topic, lambda _m: rate.add(time.monotonic()), qos, raw=True)
    if not common.spin_until(node, lambda: len(rate.times) > 0, a.timeout):
        raise ToolError(f"no message on {topic} within {a.timeout:g} s "
                        f"({node.count_publishers(topic)} publisher(s) seen)")
    start = time.monotonic()
    end = None if a.duration is None else start + a.duration
    try:
        while end is None or time.monotonic() < end:
            tick = time.monotonic() + 1.0 if end is None else min(time.monotonic() + 1.0, end)
            common.spin_until(node, lambda: time.monotonic() >= tick, tick - time.monotonic() + 0.05)
            s = rate.stats()
            print(report(s) if s else "no new messages", flush=True)
    except KeyboardInterrupt:
        pass
    return 0 if rate.stats() else 1


# -- pub -------------------------------------------------------------------------------------

def cmd_pub(a, node) -> int:
    topic = absolute(a.topic)
    msg_type = interface_type(a.type, "msg")
    msg = fill(msg_type(), parse_values(a.values))
    from ..live import topics as table
    entry = table.TOPICS.get(topic)
    qos = table_qos(entry.qos) if entry is not None else 10
    pub = node.create_publisher(msg_type, topic, qos)
    times = 1 if a.once else a.times
    wait = a.wait_matching_subscriptions if a.wait_matching_subscriptions is not None else (1 if times else 0)
    if wait and not common.spin_until(node, lambda: pub.get_subscription_count() >= wait, a.timeout):
        raise ToolError(f"{pub.get_subscription_count()} subscriber(s) of {topic} within {a.timeout:g} s, "
                        f"waiting for {wait} (-w 0 publishes regardless)")
    from rclpy.duration import Duration
    text = yaml_text(to_plain(msg))
    sep = "\n" if "\n" in text else " "  # a one-field message on the line, a nested one below it
    print(f"publisher: beginning loop\npublishing #1:{sep}{text}", flush=True)
    sent = 0
    period = 1.0 / a.rate
    try:
        while times is None or sent < times:
            pub.publish(msg)
            sent += 1
            if sent > 1:
                print(f"publishing #{sent}", flush=True)
            next_at = time.monotonic() + period
            if times is not None and sent >= times:
                break
            common.spin_until(node, lambda: time.monotonic() >= next_at, period + 0.05)
    except KeyboardInterrupt:
        return 0
    # A reader that matched this writer later than the writer matched it takes the sample only
    # at the writer's next heartbeat; exiting first would lose it. So wait for every reader's
    # acknowledgement (reliable QoS), as long as the timeout allows.
    if not pub.wait_for_all_acked(Duration(seconds=a.timeout)):
        raise ToolError(f"not every subscriber of {topic} acknowledged within {a.timeout:g} s")
    return 0


# -- arguments -------------------------------------------------------------------------------

def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description="The drill graph's topics from the venv: "
                                 "ros2 topic's list, info, echo, hz and pub (ros2cli is not on PyPI).")
    sub = ap.add_subparsers(dest="verb", required=True, metavar="{list,info,echo,hz,pub}")

    p = sub.add_parser("list", help="the graph's topics", description="Prints the topics the graph shows.")
    p.add_argument("-t", "--show-types", action="store_true", help="each topic's type(s) as well")
    p.add_argument("--spin-time", type=float, default=0.5, metavar="S",
                   help="the listing is printed once the graph has not changed for S s (default: %(default)s)")
    common.add_timeout(p, 5.0, "the graph's nodes to be discovered")
    p.set_defaults(body=cmd_list)

    p = sub.add_parser("info", help="a topic's type and its publishers and subscriptions",
                       description="Prints TOPIC's type and how many publishers and subscriptions it has.")
    p.add_argument("topic", metavar="TOPIC")
    p.add_argument("-v", "--verbose", action="store_true", help="each endpoint's node, type and QoS as well")
    common.add_timeout(p, 5.0, "the topic to be discovered")
    p.set_defaults(body=cmd_info)

    p = sub.add_parser("echo", help="print a topic's messages as YAML",
                       description="Prints each message of TOPIC as YAML, followed by ---.",
                       epilog="example: drill_topic echo /joint_states --once --field velocity")
    p.add_argument("topic", metavar="TOPIC")
    p.add_argument("type", nargs="?", metavar="TYPE",
                   help="pkg/msg/Type (default: from the publishers, the topic table or the graph)")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("-n", type=int, metavar="N", help="print N messages and exit")
    p.add_argument("--field", metavar="A.B", help="print only this field of each message, e.g. header.stamp")
    p.add_argument("--no-arr", action="store_true", help="print arrays as their type and length only")
    common.add_timeout(p, None, "the first message")
    p.set_defaults(body=cmd_echo)

    p = sub.add_parser("hz", help="a topic's publish rate",
                       description="Prints, once a second, the rate of TOPIC's messages as they arrive "
                                   "(wall clock) and the min, max and standard deviation of their periods "
                                   "over the last --window periods. Exits 1 if fewer than two arrived.")
    p.add_argument("topic", metavar="TOPIC")
    p.add_argument("type", nargs="?", metavar="TYPE", help="pkg/msg/Type (default: as for echo)")
    p.add_argument("-w", "--window", type=int, default=10000, metavar="N",
                   help="periods the statistics cover (default: %(default)s)")
    p.add_argument("--duration", type=float, metavar="S", help="measure for S s after the first message, then exit")
    common.add_timeout(p, None, "the first message")
    p.set_defaults(body=cmd_hz)

    p = sub.add_parser("pub", help="publish a message",
                       description="Publishes TYPE on TOPIC with fields VALUES (YAML), at --rate until "
                                   "Ctrl-C, or --once / --times N.",
                       epilog='example: drill_topic pub /drill/speed_setpoint std_msgs/msg/Float64 "{data: 8.0}" --once')
    p.add_argument("topic", metavar="TOPIC")
    p.add_argument("type", metavar="TYPE", help="pkg/msg/Type")
    p.add_argument("values", nargs="?", metavar="VALUES", help='fields as YAML, e.g. "{data: 8.0}" (default: {})')
    p.add_argument("-r", "--rate", type=float, default=1.0, metavar="HZ", help="messages a second (default: %(default)s)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    g.add_argument("-t", "--times", type=int, metavar="N", help="publish N messages and exit")
    p.add_argument("-w", "--wait-matching-subscriptions", type=int, metavar="N",
                   help="first wait for N subscribers (default: 1 with --once or --times, else 0)")
    common.add_timeout(p, common.DEFAULT_TIMEOUT, "subscribers and their acknowledgements")
    p.set_defaults(body=cmd_pub)
    return ap


def main(argv: list[str] | None = None) -> int:
    own, ros_args = common.split_ros_args(list(sys.argv[1:] if argv is None else argv))
    a = parser().parse_args(own)
    if getattr(a, "n", None) is not None and a.n < 1:
        parser().error("-n must be at least 1")
    if a.verb == "pub" and a.rate <= 0:
        parser().error("--rate must be above 0")
    interrupt = 0 if a.verb in ("echo", "hz", "pub") else 130
    return common.run(PROG, a.body, a, ros_args, on_interrupt=interrupt)


if __name__ == "__main__":
    sys.exit(main())
