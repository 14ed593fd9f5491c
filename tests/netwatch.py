"""Count DDS packets per network interface (a raw AF_PACKET sniffer; Linux, root).

Used by test_network.py around a graph run: any UDP datagram to or from the RTPS port range on
an interface other than loopback means a packet left (or could have left) this machine. It
only listens; it sends nothing.
"""

import socket
import struct
import threading
import time

ETH_P_ALL = 0x0003
ETH_P_IP = 0x0800
ETH_P_IPV6 = 0x86DD
# RTPS well-known ports: 7400 + 250 * domain + offsets, domains 0..232.
RTPS_PORTS = range(7400, 7400 + 250 * 233 + 20)


def interfaces() -> list:
    """Every network interface except loopback."""
    return [name for _, name in socket.if_nameindex() if name != 'lo']


def all_interfaces() -> list:
    return [name for _, name in socket.if_nameindex()]


def udp_ports(frame: bytes):
    """(source port, destination port) of a UDP datagram in an Ethernet frame, else None."""
    if len(frame) < 14:
        return None
    ethertype = struct.unpack('!H', frame[12:14])[0]
    if ethertype == ETH_P_IP and len(frame) >= 34:
        ihl = (frame[14] & 0x0F) * 4
        if frame[23] != 17:  # not UDP
            return None
        off = 14 + ihl
    elif ethertype == ETH_P_IPV6 and len(frame) >= 54:
        if frame[20] != 17:
            return None
        off = 54
    else:
        return None
    if len(frame) < off + 4:
        return None
    return struct.unpack('!HH', frame[off:off + 4])


class NetWatch:
    """Sniff the non-loopback interfaces in a background thread while a block runs."""

    def __init__(self):
        #: RTPS datagrams seen per interface name.
        self.rtps = {}
        self.samples = []
        self._stop = threading.Event()
        self._socks = []
        for name in all_interfaces():
            sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            sock.bind((name, 0))
            sock.settimeout(0.1)
            self._socks.append((name, sock))
        self._threads = [threading.Thread(target=self._run, args=(n, s), daemon=True)
                         for n, s in self._socks]

    def _run(self, name, sock):
        while not self._stop.is_set():
            try:
                frame = sock.recv(65535)
            except socket.timeout:
                continue
            except OSError:
                return
            ports = udp_ports(frame)
            if ports and (ports[0] in RTPS_PORTS or ports[1] in RTPS_PORTS):
                self.rtps[name] = self.rtps.get(name, 0) + 1
                if name != 'lo' and len(self.samples) < 5:
                    self.samples.append((name, ports))

    def outside_loopback(self) -> int:
        return sum(n for name, n in self.rtps.items() if name != 'lo')

    def __enter__(self):
        for t in self._threads:
            t.start()
        time.sleep(0.2)
        return self

    def __exit__(self, *exc):
        time.sleep(0.5)
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2)
        for _, sock in self._socks:
            sock.close()
        return False
