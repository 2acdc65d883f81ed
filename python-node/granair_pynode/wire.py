"""The wire format of docs/protocol.md: envelope, payload and raw array frames over a ZeroMQ
DEALER, with the receive checks of "Receive checks" (frame count, lengths, checksum, sequence,
run id) and the trace lines of "Trace format"."""

import ctypes
import json
import time

import numpy as np
import zmq

from granair.v1 import envelope_pb2 as env

PROTOCOL_MAJOR = env.PROTOCOL_MAJOR
PROTOCOL_MINOR = 5  # docs/writing-a-node.md section 3: 1.5 is what this node reads
HEARTBEAT_SUFFIX = ".hb"

# XXH3-64 (seed 0) from Debian's libxxhash0, the library granair's own nodes link
# (tools/granair.sh installs libxxhash-dev, which depends on it).
_xxh = ctypes.CDLL("libxxhash.so.0")
_xxh.XXH3_64bits.restype = ctypes.c_uint64
_xxh.XXH3_64bits.argtypes = [ctypes.c_char_p, ctypes.c_size_t]


def xxh3_64(data: bytes) -> int:
    return _xxh.XXH3_64bits(data, len(data))


_DTYPES = {env.FLOAT64: np.dtype("<f8"), env.UINT64: np.dtype("<u8"), env.FLOAT32: np.dtype("<f4")}


class ProtocolError(Exception):
    """The coordinator broke the protocol: the node sends Error and exits 5."""


class Malformed(ProtocolError):
    """A message that fails the receive checks of protocol.md."""


def type_name(t: int) -> str:
    try:
        return env.MessageType.Name(t)
    except ValueError:
        return "type %d" % t


def checksum(payload: bytes, frames, arrays_checksummed: bool) -> int:
    if not arrays_checksummed:
        return xxh3_64(payload)
    digests = b"".join(xxh3_64(f).to_bytes(8, "little") for f in frames)
    return xxh3_64(payload + digests)


class Message:
    """A received message: its envelope, payload bytes and array frames by name."""

    def __init__(self, envelope, payload: bytes, frames):
        self.envelope = envelope
        self.type = envelope.type
        self.payload = payload
        self._arrays = {d.name: (d, f) for d, f in zip(envelope.arrays, frames)}

    def parse(self, cls):
        m = cls()
        try:
            m.ParseFromString(self.payload)
        except Exception as e:  # protobuf raises DecodeError
            raise ProtocolError("the %s payload does not parse: %s" % (type_name(self.type), e))
        return m

    def array(self, name: str, dtype: int, components: int, count: int) -> np.ndarray:
        """The array `name`, checked by dtype, components and count (Message::array); shape
        (count, components)."""
        if name not in self._arrays:
            raise ProtocolError("%s has no array '%s'" % (type_name(self.type), name))
        d, f = self._arrays[name]
        if d.dtype != dtype or d.components != components or d.count != count:
            raise ProtocolError(
                "%s array '%s' is %s x%d, %d elements; expected %s x%d, %d elements"
                % (type_name(self.type), name, env.DType.Name(d.dtype) if d.dtype in _DTYPES
                   else d.dtype, d.components, d.count, env.DType.Name(dtype), components, count))
        return np.frombuffer(f, dtype=_DTYPES[dtype]).reshape(count, components)


class Trace:
    """One JSON line per message on the command connection (protocol.md, "Trace format")."""

    def __init__(self, path: str, node: str, pid: int):
        self.node = node
        self.file = open(path, "w", buffering=1)
        self._line({"dir": "start", "pid": pid})

    def _line(self, fields):
        line = {"t": round(time.clock_gettime(time.CLOCK_MONOTONIC), 9), "node": self.node}
        line.update(fields)
        self.file.write(json.dumps(line, separators=(",", ":")) + "\n")

    def record(self, direction, mtype, tick, seq, payload_msg, array_names):
        f = {"dir": direction, "type": type_name(mtype), "tick": tick, "seq": seq}
        if mtype == env.ADVANCE:
            f["target_tick"] = payload_msg.target_tick
            f["substeps"] = payload_msg.substeps
        elif mtype == env.ADVANCED:
            f["tick_reached"] = payload_msg.tick_reached
        elif mtype in (env.GRID_FIELDS, env.PARTICLE_STATE, env.PARTICLE_FLUID_FORCES):
            f["data_tick"] = payload_msg.tick
        if array_names:
            f["arrays"] = list(array_names)
        self._line(f)


class Endpoint:
    """One DEALER connection to the coordinator's ROUTER. Counts its own sequence numbers and
    checks the coordinator's (per connection), sets and checks the run id."""

    def __init__(self, ctx, endpoint: str, identity: str, sender: str, curve=None):
        self.sock = ctx.socket(zmq.DEALER)
        self.sock.setsockopt(zmq.LINGER, 2000)
        self.sock.setsockopt(zmq.ROUTING_ID, identity.encode())
        if curve:
            self.sock.curve_secretkey, self.sock.curve_publickey, self.sock.curve_serverkey = curve
        self.sock.connect(endpoint)
        self.sender = sender
        self.run_id = ""
        self.expect_run_id = None
        self.checksum_arrays = False
        self.sent = 0
        self.received = 0  # the coordinator's last sequence number on this connection
        self.bytes_sent = 0
        self.bytes_received = 0
        self.messaging_s = 0.0

    def send(self, mtype: int, payload_msg, tick: int, arrays=()):
        """arrays: (name, dtype, numpy array of shape (count, components) or (count,))."""
        payload = payload_msg.SerializeToString()
        e = env.Envelope(protocol_major=PROTOCOL_MAJOR, protocol_minor=PROTOCOL_MINOR,
                         type=mtype, run_id=self.run_id, sender=self.sender, tick=tick,
                         sequence=self.sent + 1, payload_length=len(payload),
                         arrays_checksummed=self.checksum_arrays)
        frames = []
        for name, dtype, values in arrays:
            a = np.ascontiguousarray(values, dtype=_DTYPES[dtype])
            count = a.shape[0]
            components = 1 if a.ndim == 1 else a.shape[1]
            e.arrays.add(name=name, dtype=dtype, count=count, components=components)
            frames.append(a.tobytes())
        e.payload_checksum = checksum(payload, frames, self.checksum_arrays)
        parts = [e.SerializeToString(), payload] + frames
        t0 = time.monotonic()
        self.sock.send_multipart(parts, copy=True)
        self.messaging_s += time.monotonic() - t0
        self.sent += 1
        self.bytes_sent += sum(len(p) for p in parts)
        return self.sent

    def receive(self, timeout_ms: int):
        """The next message, None on timeout; raises Malformed on a failed check."""
        if not self.sock.poll(timeout_ms):
            return None
        t0 = time.monotonic()  # the time inside the call, not the wait for a message
        parts = self.sock.recv_multipart()
        self.messaging_s += time.monotonic() - t0
        self.bytes_received += sum(len(p) for p in parts)
        if len(parts) < 2:
            raise Malformed("a message of %d frame(s) from the coordinator (at least 2: envelope "
                            "and payload)" % len(parts))
        e = env.Envelope()
        try:
            e.ParseFromString(parts[0])
        except Exception as err:
            raise Malformed("an envelope from the coordinator does not parse: %s" % err)
        what = "%s from %s" % (type_name(e.type), e.sender or "the coordinator")
        if e.protocol_major != PROTOCOL_MAJOR:
            raise Malformed("%s speaks protocol major %d, this node %d"
                            % (what, e.protocol_major, PROTOCOL_MAJOR))
        if e.type == env.MESSAGE_TYPE_UNSPECIFIED or e.type not in env.MessageType.values():
            raise Malformed("a message of unknown type %d from the coordinator" % e.type)
        payload, frames = parts[1], parts[2:]
        if len(payload) != e.payload_length:
            raise Malformed("%s: payload of %d bytes, the envelope says %d (truncated?)"
                            % (what, len(payload), e.payload_length))
        if len(frames) != len(e.arrays):
            raise Malformed("%s: %d array frame(s), the envelope declares %d"
                            % (what, len(frames), len(e.arrays)))
        for d, f in zip(e.arrays, frames):
            if d.HasField("shared"):
                raise Malformed("%s: array '%s' is in shared memory, which this node never "
                                "allows (the coordinator forwards arrays as frames)" % (what, d.name))
            if d.dtype not in _DTYPES or d.components == 0:
                raise Malformed("%s: array '%s' has dtype %d and %d components"
                                % (what, d.name, d.dtype, d.components))
            want = d.count * d.components * _DTYPES[d.dtype].itemsize
            if len(f) != want:
                raise Malformed("%s: array '%s' frame is %d bytes, its descriptor implies %d"
                                % (what, d.name, len(f), want))
        if checksum(payload, frames, e.arrays_checksummed) != e.payload_checksum:
            raise Malformed("%s fails its checksum (corrupted bytes)" % what)
        if e.sequence != self.received + 1:
            if e.sequence <= self.received:
                raise Malformed("%s: sequence %d after %d: a duplicated message"
                                % (what, e.sequence, self.received))
            raise Malformed("%s: sequence %d after %d: %d message(s) were lost"
                            % (what, e.sequence, self.received, e.sequence - self.received - 1))
        self.received = e.sequence
        if self.expect_run_id is not None and e.run_id != self.expect_run_id:
            raise Malformed("%s is of run '%s', this node is in run '%s'"
                            % (what, e.run_id, self.expect_run_id))
        return Message(e, payload, frames)

    def close(self):
        self.sock.close()
