"""python-dem-node: a DEM node of granair written from docs/writing-a-node.md alone.

Sections of the guide, as this file follows them: 1 command line and exit codes (main), 2-3
connections and handshake (Node.handshake), 4 heartbeats (Heartbeats), 5 Setup and Ready,
6 Advance and data (Node.serve, Node.advance), 10 errors, Shutdown and Bye. The physics of
sections 5-8 is dem.py."""

import argparse
import os
import secrets
import socket
import sys
import threading
import time

import numpy as np
import zmq

from granair.v1 import envelope_pb2 as env
from granair.v1 import exchange_pb2 as ex
from granair.v1 import session_pb2 as ses

from . import dem, wire

# Exit codes (docs/writing-a-node.md section 1).
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_REJECTED, EXIT_LOST, EXIT_PROTOCOL = 0, 1, 2, 3, 4, 5
SOFTWARE = "granair python-dem-node 0.1.0"

PROVIDES = ["id", "position", "velocity", "angular_velocity", "radius", "force"]
CONSUMES = ["drag_coefficient", "gas_velocity", "pressure_gradient", "force"]
# Informative model names (section 3); no "checkpoint": this node keeps no state for restarts.
MODELS = ["gravity", "contact_hooke_history", "moving_walls", "pressure_gradient_force",
          "drag_per_substep", "fluid_force_fixed"]

quiet = False


def log(level, text):
    if level == "info" and quiet:
        return
    try:
        sys.stderr.write("python-dem-node [%s] %s\n" % (level, text))
        sys.stderr.flush()
    except OSError:  # stderr gone (a closed pipe): the exit code still tells what happened
        pass


class Lost(Exception):
    """The coordinator went silent: exit 4."""


class Progress:
    """What the heartbeats report (section 4). Written by the main thread, read by the
    heartbeat thread; each field is one Python object, so a reader sees a whole value."""

    def __init__(self):
        self.tick, self.substep, self.total, self.busy = 0, 0, 0, False
        self.lost = False

    def begin(self, total):
        self.substep, self.total, self.busy = 0, total, True

    def set(self, done):
        if self.lost:
            raise Lost()
        self.substep = done

    def end(self, tick):
        self.tick, self.busy = tick, False


class Heartbeats(threading.Thread):
    """The heartbeat connection ID.hb, its own socket in its own thread: sends the progress
    every heartbeat_interval_s and flags the coordinator lost after coordinator_timeout_s of
    silence on it."""

    def __init__(self, ctx, opts, identity, welcome, progress, curve):
        super().__init__(daemon=True)
        self.ep = wire.Endpoint(ctx, opts.connect, identity + wire.HEARTBEAT_SUFFIX, opts.name,
                                curve)
        self.ep.run_id = welcome.run_id
        self.ep.expect_run_id = welcome.run_id
        self.ep.checksum_arrays = welcome.checksum_arrays
        self.interval = welcome.heartbeat_interval_s if welcome.heartbeat_interval_s > 0 else 0.2
        self.timeout = welcome.coordinator_timeout_s if welcome.coordinator_timeout_s > 0 else 10
        self.progress = progress
        self.stopping = threading.Event()
        self.error = None

    def run(self):
        last_heard = time.monotonic()
        next_send = time.monotonic()
        while not self.stopping.is_set():
            now = time.monotonic()
            if now >= next_send:
                p = self.progress
                hb = ses.Heartbeat(tick=p.tick, busy=p.busy)
                if p.busy:
                    hb.substep, hb.substeps_total = p.substep, p.total
                self.ep.send(env.HEARTBEAT, hb, p.tick)
                next_send += self.interval
            try:
                m = self.ep.receive(20)
            except wire.Malformed as e:
                self.error = "on the heartbeat connection: %s" % e
                m = True  # it was a sign of life; the main thread reports the error
            if m is not None:
                last_heard = time.monotonic()
            if time.monotonic() - last_heard > self.timeout and not self.progress.lost:
                self.progress.lost = True
                log("error", "the coordinator sent nothing for %g s: stopping" % self.timeout)

    def stop(self):
        self.stopping.set()
        self.join()
        self.ep.close()


class Node:
    def __init__(self, opts):
        self.opts = opts
        self.started = time.monotonic()
        self.identity = "%s-%d-%s" % (opts.name, os.getpid(), secrets.token_hex(4))
        self.ctx = zmq.Context()
        self.curve = read_curve(opts)
        self.cmd = wire.Endpoint(self.ctx, opts.connect, self.identity, opts.name, self.curve)
        self.trace = wire.Trace(opts.trace, opts.name, os.getpid()) if opts.trace else None
        self.progress = Progress()
        self.heartbeats = None
        self.dem = None
        self.compute_s = 0.0
        self.welcome = None

    # -- sending ---------------------------------------------------------------------------
    def tick(self):
        return self.dem.tick if self.dem else 0

    def send(self, mtype, payload, arrays=()):
        if self.trace:
            self.trace.record("send", mtype, self.tick(), self.cmd.sent + 1, payload,
                              [a[0] for a in arrays])
        self.cmd.send(mtype, payload, self.tick(), arrays)

    def send_error(self, reason):
        log("error", reason)
        self.send(env.ERROR, ses.Error(node=self.opts.name, tick=self.tick(), reason=reason))

    def traced(self, m, payload=None):
        if self.trace:
            self.trace.record("recv", m.type, m.envelope.tick, m.envelope.sequence, payload,
                              [d.name for d in m.envelope.arrays])

    # -- section 3 -------------------------------------------------------------------------
    def handshake(self):
        secret = os.environ.pop("GRANAIR_NODE_SECRET", "")
        hello = ses.Hello(role=ses.ROLE_DEM, node_name=self.opts.name,
                          protocol_major=wire.PROTOCOL_MAJOR, protocol_minor=wire.PROTOCOL_MINOR,
                          pid=os.getpid(), host=socket.gethostname(), software=SOFTWARE,
                          spawn_secret=secret)
        hello.capabilities.provides.extend(PROVIDES)
        hello.capabilities.consumes.extend(CONSUMES)
        hello.capabilities.models.extend(MODELS)
        self.send(env.HELLO, hello)
        deadline = time.monotonic() + self.opts.wait
        while time.monotonic() < deadline:
            try:
                m = self.cmd.receive(100)
            except wire.Malformed as e:
                log("error", "the coordinator sent a malformed message: %s" % e)
                return EXIT_PROTOCOL
            if m is None:
                continue
            self.traced(m)
            if m.type == env.REJECT:
                log("error", "the coordinator refused this node: %s" % m.parse(ses.Reject).reason)
                return EXIT_REJECTED
            if m.type == env.WELCOME:
                self.welcome = m.parse(ses.Welcome)
                self.cmd.run_id = self.welcome.run_id
                self.cmd.expect_run_id = self.welcome.run_id
                self.cmd.checksum_arrays = self.welcome.checksum_arrays
                return EXIT_OK
            log("error", "expected WELCOME from the coordinator, got %s" % wire.type_name(m.type))
            return EXIT_PROTOCOL
        log("error", "no answer from a coordinator at %s within %g s"
            % (self.opts.connect, self.opts.wait))
        return EXIT_LOST

    def run(self):
        code = self.handshake()
        if code != EXIT_OK:
            return code
        self.heartbeats = Heartbeats(self.ctx, self.opts, self.identity, self.welcome,
                                     self.progress, self.curve)
        self.heartbeats.start()
        code = self.serve()
        self.heartbeats.stop()
        if code == EXIT_OK:
            hb = self.heartbeats.ep
            c = ses.NodeCounters(
                compute_s=self.compute_s, steps=self.dem.steps_done if self.dem else 0,
                messages_sent=self.cmd.sent + hb.sent + 1,  # + this Bye
                messages_received=self.cmd.received + hb.received,
                bytes_sent=self.cmd.bytes_sent + hb.bytes_sent,
                bytes_received=self.cmd.bytes_received + hb.bytes_received,
                messaging_s=self.cmd.messaging_s + hb.messaging_s,
                wall_s=time.monotonic() - self.started)
            self.send(env.BYE, ses.Bye(counters=c))
        self.cmd.close()
        self.ctx.term()
        return code

    # -- sections 5, 6, 10 -----------------------------------------------------------------
    def serve(self):
        fluid_pending = None
        while True:
            if self.progress.lost:
                return EXIT_LOST
            if self.heartbeats.error:
                self.send_error("the coordinator sent a malformed message " + self.heartbeats.error)
                return EXIT_PROTOCOL
            try:
                m = self.cmd.receive(100)
            except wire.Malformed as e:
                self.send_error("the coordinator sent a malformed message: %s" % e)
                return EXIT_PROTOCOL
            if m is None:
                continue
            try:
                if m.type == env.SETUP:
                    self.traced(m)
                    if self.dem is not None:
                        raise wire.ProtocolError("a second SETUP")
                    self.setup(m.parse(ses.Setup))
                elif m.type == env.PARTICLE_FLUID_FORCES:
                    self.traced(m, m.parse(ex.ParticleFluidForces))
                    if self.dem is None:
                        raise wire.ProtocolError("PARTICLE_FLUID_FORCES before SETUP")
                    fluid_pending = m
                elif m.type == env.ADVANCE:
                    a = m.parse(ses.Advance)
                    self.traced(m, a)
                    if self.dem is None:
                        raise wire.ProtocolError("ADVANCE before SETUP")
                    if fluid_pending is not None:
                        self.accept_fluid(fluid_pending)
                        fluid_pending = None
                    self.advance(a)
                elif m.type == env.SHUTDOWN:
                    self.traced(m)
                    log("info", "shutdown: %s" % m.parse(ses.Shutdown).reason)
                    return EXIT_OK
                else:
                    self.traced(m)
                    why = ("unexpected %s from the coordinator" % wire.type_name(m.type))
                    if m.type in (env.SAVE_STATE, env.RESTORE_STATE):
                        why += ": this node has no checkpoint capability"
                    raise wire.ProtocolError(why)
            except Lost:
                return EXIT_LOST
            except wire.ProtocolError as e:
                self.send_error(str(e))
                return EXIT_PROTOCOL
            except dem.InputError as e:
                self.send_error(str(e))
                return EXIT_FAILED
            except Exception as e:  # a bug or numerical failure in the solver
                self.send_error("python-dem-node failed: %s: %s" % (type(e).__name__, e))
                return EXIT_FAILED

    def setup(self, setup):
        t0 = time.monotonic()
        if setup.WhichOneof("part") != "dem":
            raise dem.InputError("the DEM node got a setup without a DEM part")
        if setup.restore:
            raise wire.ProtocolError("a SETUP with restore set: this node has no checkpoint "
                                     "capability")
        self.dem = dem.Dem(setup)
        if self.dem.settle_steps > 0:
            self.progress.begin(self.dem.settle_steps)
            self.dem.settle(self.progress.set)
            log("info", "settled %d particles for %d steps" % (self.dem.count,
                                                                self.dem.settle_steps))
        self.progress.end(self.dem.tick)
        self.compute_s += time.monotonic() - t0
        self.send(env.READY, ses.Ready(tick=self.dem.tick, particle_count=self.dem.count))

    def accept_fluid(self, m):
        pff = m.parse(ex.ParticleFluidForces)
        n = self.dem.count
        if pff.count != n:
            raise wire.ProtocolError("PARTICLE_FLUID_FORCES for %d particles; this DEM has %d"
                                     % (pff.count, n))
        ids = m.array("id", env.UINT64, 1, n)[:, 0]
        if self.dem.fixed:
            self.dem.set_fluid(ids, force=m.array("force", env.FLOAT64, 3, n))
        else:
            self.dem.set_fluid(ids, gamma=m.array("drag_coefficient", env.FLOAT64, 1, n)[:, 0],
                               u=m.array("gas_velocity", env.FLOAT64, 3, n),
                               grad_p=m.array("pressure_gradient", env.FLOAT64, 3, n))

    def advance(self, a):
        tick = self.dem.tick
        target, substeps = a.target_tick, a.substeps
        if target < tick or (target > tick and substeps < 1) or (target == tick and substeps != 0):
            raise wire.ProtocolError("cannot advance from tick %d to tick %d in %d substeps"
                                     % (tick, target, substeps))
        if substeps != target - tick:
            raise wire.ProtocolError("a DEM advance takes one substep per tick: %d ticks in %d "
                                     "substeps" % (target - tick, substeps))
        t0 = time.monotonic()
        self.progress.begin(substeps)
        self.dem.advance(substeps, self.progress.set)
        outputs = []
        if a.send_particle_state:
            d = self.dem
            state = ex.ParticleState(tick=d.tick, time_s=d.tick * d.dt, count=d.count)
            outputs.append((env.PARTICLE_STATE, state, [
                ("id", env.UINT64, np.arange(d.count, dtype=np.uint64)),
                ("position", env.FLOAT64, d.x), ("velocity", env.FLOAT64, d.v),
                ("angular_velocity", env.FLOAT64, d.w), ("radius", env.FLOAT64, d.r),
                ("force", env.FLOAT64, d.total_force())]))
        # send_fields: a DEM's GridFields are never asked for by this coordinator (section 6);
        # this node maps no particles onto a grid, so it sends none.
        elapsed = time.monotonic() - t0
        self.compute_s += elapsed
        for mtype, payload, arrays in outputs:
            self.send(mtype, payload, arrays)
        # Busy until the outputs are out (section 4: the coordinator holds an idle node that has
        # not answered to half the heartbeat timeout).
        self.progress.end(self.dem.tick)
        self.send(env.ADVANCED, ses.Advanced(tick_reached=self.dem.tick, substeps_done=substeps,
                                             compute_s=elapsed))


def read_curve(opts):
    """CURVE keys for nodes.curve (protocol.md, "Security"): Z85 key files."""
    if not opts.curve_key and not opts.server_key:
        return None
    if not (opts.curve_key and opts.server_key):
        raise SystemExit("python-dem-node: --curve-key and --server-key go together")
    return read_keys(opts.curve_key, opts.server_key)


def one_key(path):
    """The one key of a key file as `coordinator --make-keys` writes it: the first word of each
    line that is not a comment ("# ..."), 40 Z85 characters."""
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise SystemExit("python-dem-node: cannot read the key file '%s': %s" % (path, e))
    keys = []
    for line in lines:
        words = line.split()
        if not words or words[0] == "#" or (words[0][0] == "#" and line.find("# ") == line.find("#")):
            continue
        keys.append(words[0])
    if len(keys) != 1 or len(keys[0]) != 40:
        raise SystemExit("python-dem-node: the key file '%s' must hold one CURVE key (40 Z85 "
                         "characters), it holds %d word(s)" % (path, len(keys)))
    return keys[0].encode()


def read_keys(secret_path, server_path):
    secret = one_key(secret_path)
    return secret, zmq.curve_public(secret), one_key(server_path)


def main(argv=None):
    global quiet
    p = argparse.ArgumentParser(
        prog="python-dem-node",
        description="A DEM node of granair in Python (docs/python-node.md): spheres under "
                    "gravity, linear spring-dashpot contacts, plane walls, the gas force of the "
                    "physics contract. The coordinator starts it as PROGRAM --connect ENDPOINT "
                    "--name dem.",
        epilog="Exit codes: 0 shut down (after Bye), 1 the solver failed (Error sent), 2 bad "
               "command line, 3 refused at the handshake, 4 no coordinator, 5 the coordinator "
               "broke the protocol (Error sent).")
    p.add_argument("--connect", required=True, metavar="ENDPOINT",
                   help="the coordinator's ZeroMQ endpoint, e.g. tcp://127.0.0.1:5555")
    p.add_argument("--name", default="dem", help="node name (default dem)")
    p.add_argument("--trace", metavar="FILE", help="write a JSON line per command message")
    p.add_argument("--quiet", action="store_true", help="errors only on stderr")
    p.add_argument("--wait", type=float, default=60.0, metavar="S",
                   help="seconds to wait for Welcome (default 60)")
    p.add_argument("--curve-key", metavar="FILE", help="this node's CURVE key pair file")
    p.add_argument("--server-key", metavar="FILE", help="the coordinator's CURVE public key file")
    opts = p.parse_args(argv)  # exits 2 on a bad command line, 0 after --help
    quiet = opts.quiet
    if not opts.wait > 0:
        p.error("--wait must be positive")
    try:
        node = Node(opts)
    except OSError as e:
        log("error", "cannot start: %s" % e)
        return EXIT_USAGE
    except zmq.ZMQError as e:
        log("error", "cannot connect to %s: %s" % (opts.connect, e))
        return EXIT_USAGE
    return node.run()
