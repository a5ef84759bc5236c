"""Subprocess for the isolation test: publish measurements on one domain for a while, then exit.

Usage: python _isolation_publisher.py DOMAIN|own SECONDS
``own`` leases a free domain exactly as a second test run would.
"""

from __future__ import annotations

import sys
import time

import rclpy

import empact_msgs_py as m
from empact_msgs_py import ros
from empact_msgs_py.topics import spec_for_topic
from empact_ws.testing import lease_domain


def main() -> None:
    which, seconds = sys.argv[1], float(sys.argv[2])
    domain = lease_domain().domain_id if which == "own" else int(which)
    print(domain, flush=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node("isolation_publisher", context=context)
    spec = spec_for_topic("/empact/measurement")
    pub = node.create_publisher(ros.carrier_type(m.Measurement), spec.name, ros.qos_profile(spec.qos))
    fields = [a for j in m.Measurement.JOINTS for a in j[1:] if a is not None]
    end = time.monotonic() + seconds
    k = 0
    while time.monotonic() < end:
        pub.publish(ros.to_msg(m.Measurement(stamp_ns=k, **dict.fromkeys(fields, 1.0))))
        k += 1
        time.sleep(0.005)
    node.destroy_node()
    rclpy.try_shutdown(context=context)


if __name__ == "__main__":
    main()
