#!/usr/bin/env python3
"""Change a running QEMU board through its gdb stub (the remote protocol), then let it run on.

Usage: tests/support/gdb_stub.py SOCKET flip ADDRESS   flip bit 2 of the byte at ADDRESS
       tests/support/gdb_stub.py SOCKET pc ADDRESS     continue the core at ADDRESS
       tests/support/gdb_stub.py SOCKET where          print the core's pc (hexadecimal)
       tests/support/gdb_stub.py SOCKET fault-in FUNCTION ADDRESS
             run the core (started stopped, QEMU's -S) until it enters FUNCTION,
             then continue it at ADDRESS: a fault inside FUNCTION

SOCKET: the Unix socket of QEMU's `-gdb unix:SOCKET,server=on,wait=off`;
ADDRESS in hexadecimal. The stub stops the core while connected and writes
past the MMU's permissions (QEMU's debug access), so a read-only page can be
changed; each write is read back. Exit 1 with the reason when the stub does
not answer as expected; every read is bounded by a 10 s timeout.
"""
import socket
import struct
import sys

# The pc in the g/G packets' block of AArch64 registers (x0-x30, sp, pc,
# cpsr; QEMU answers p/P only to a client that read its target description).
PC_OFFSET_HEX = 32 * 8 * 2


class Stub:
    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX)
        self.sock.settimeout(10)
        self.sock.connect(path)
        self.buf = b""

    def reply(self):
        """The next packet from the stub (acknowledged); '+' acks skipped."""
        while True:
            start = self.buf.find(b"$")
            end = self.buf.find(b"#", start) if start >= 0 else -1
            if end >= 0 and len(self.buf) >= end + 3:
                body, self.buf = self.buf[start + 1:end].decode(), self.buf[end + 3:]
                self.sock.sendall(b"+")
                return body
            more = self.sock.recv(4096)
            if not more:
                sys.exit("gdb_stub: the stub closed the connection")
            self.buf += more

    def packet(self, body, skip_stops=True):
        self.sock.sendall(b"$%s#%02x" % (body.encode(), sum(body.encode()) & 0xFF))
        while True:
            r = self.reply()
            if not (skip_stops and r[:1] in ("T", "S")):
                return r


def set_pc(stub, addr):
    value = struct.pack("<Q", addr).hex()
    regs = stub.packet("g")
    if len(regs) < PC_OFFSET_HEX + 16:
        sys.exit("gdb_stub: the stub gave %d hex digits of registers" % len(regs))
    regs = regs[:PC_OFFSET_HEX] + value + regs[PC_OFFSET_HEX + 16:]
    if stub.packet("G" + regs) != "OK":
        sys.exit("gdb_stub: the stub did not set the pc")
    if stub.packet("g")[PC_OFFSET_HEX:PC_OFFSET_HEX + 16] != value:
        sys.exit("gdb_stub: the pc does not read back 0x%x" % addr)


def main():
    if not (len(sys.argv) == 4 and sys.argv[2] in ("flip", "pc")
            or len(sys.argv) == 3 and sys.argv[2] == "where"
            or len(sys.argv) == 5 and sys.argv[2] == "fault-in"):
        sys.exit(__doc__.split("\n\n")[1])
    stub = Stub(sys.argv[1])
    addr = int(sys.argv[-1], 16) if len(sys.argv) >= 4 else 0
    stub.packet("?", skip_stops=False)
    if sys.argv[2] == "fault-in":
        function = int(sys.argv[3], 16)
        if stub.packet("Z0,%x,4" % function) != "OK":
            sys.exit("gdb_stub: no breakpoint at 0x%x" % function)
        stop = stub.packet("c", skip_stops=False)  # the stop at the breakpoint
        if stop[:1] not in ("T", "S"):
            sys.exit("gdb_stub: the core did not stop at 0x%x (%s)" % (function, stop))
        if stub.packet("z0,%x,4" % function) != "OK":
            sys.exit("gdb_stub: the breakpoint at 0x%x stays" % function)
        set_pc(stub, addr)
    elif sys.argv[2] == "where":
        regs = stub.packet("g")
        print("%x" % struct.unpack("<Q", bytes.fromhex(regs[PC_OFFSET_HEX:PC_OFFSET_HEX + 16]))[0])
    elif sys.argv[2] == "flip":
        old = int(stub.packet("m%x,1" % addr), 16)
        if stub.packet("M%x,1:%02x" % (addr, old ^ 0x04)) != "OK":
            sys.exit("gdb_stub: the stub did not write 0x%x" % addr)
        if int(stub.packet("m%x,1" % addr), 16) != old ^ 0x04:
            sys.exit("gdb_stub: 0x%x does not read back flipped" % addr)
    else:
        set_pc(stub, addr)
    if stub.packet("D") != "OK":
        sys.exit("gdb_stub: the stub did not detach")


if __name__ == "__main__":
    main()
