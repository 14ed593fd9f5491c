"""Issue 8: no DDS packet leaves loopback during a graph run.

A raw sniffer (tests/netwatch.py; it only listens) counts UDP datagrams of the RTPS port range on
every interface while a real graph runs: discovery, data and shutdown. With
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and the 127.0.0.1-only Fast DDS profile
(config/fastdds_localhost.xml) the count outside loopback must be zero, while the same sniffer
sees the run's own traffic on loopback (so a zero is a real zero). Needs root for raw sockets,
as CI has.
"""

import os
import struct
import subprocess
import sys

import pytest

from netwatch import NetWatch, interfaces, udp_ports

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_parser_finds_udp_ports_in_ipv4_and_ipv6_frames():
    eth4 = b'\0' * 12 + struct.pack('!H', 0x0800)
    ip4 = bytes([0x45]) + b'\0' * 8 + bytes([17]) + b'\0' * 10
    assert udp_ports(eth4 + ip4 + struct.pack('!HH', 51000, 7412) + b'\0' * 4) == (51000, 7412)
    tcp4 = bytes([0x45]) + b'\0' * 8 + bytes([6]) + b'\0' * 10
    assert udp_ports(eth4 + tcp4 + b'\0' * 8) is None
    eth6 = b'\0' * 12 + struct.pack('!H', 0x86DD)
    ip6 = b'\0' * 6 + bytes([17]) + b'\0' * 33
    assert udp_ports(eth6 + ip6 + struct.pack('!HH', 7400, 7401)) == (7400, 7401)


@pytest.mark.graph
def test_no_dds_packet_leaves_loopback_during_a_graph_run(tmp_path, ros_domain):
    assert os.geteuid() == 0, 'the packet check needs root (raw sockets), as CI has'
    assert interfaces(), 'no interface besides loopback: nothing to check'
    with NetWatch() as watch:
        out = subprocess.run([sys.executable, '-m', 'aj_bringup.cli', 'run', 'shrl',
                              '--episodes', '1', '--max-steps', '60', '--seed', '2',
                              '--out', str(tmp_path / 'run')],
                             cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert (tmp_path / 'run' / 'episodes.csv').read_text().count('\n') == 2
    assert watch.rtps.get('lo', 0) > 100, f'the sniffer saw no DDS traffic on lo: {watch.rtps}'
    assert watch.outside_loopback() == 0, f'DDS packets outside loopback: {watch.samples}'
