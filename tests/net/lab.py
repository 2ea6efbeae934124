"""A virtual network of hosts for DDS tests: network namespaces joined by veth pairs through a bridge.

Every host is a network namespace of its own with loopback and one interface `eth0` (10.77.N.i/24); the
bridge lives in a namespace of its own (the "switch"), so nothing touches the machine's own interfaces
and no traffic can leave the namespaces this lab made (docs/design.md §DDS). Faults are nftables rules
on the bridge's ports (this kernel has no netem): a partition drops everything to and from a host's
port, a mute everything a host sends (one way), loss drops a random share of the frames. A delayed
host's link runs through a userspace delay line in the switch's namespace (tests/net/delay.py).

Used by tests/net/partition.py, static_peers.py and secure_handshake.py (CI), sites.py and
benches/network.sh (the long version). Needs root, iproute2, nftables and, for a delayed host,
ethtool (`apt-get install nftables ethtool`).
"""
import glob
import json
import os
import signal
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def sh(*args, check=True, ns=None, capture=False):
    cmd = list(args)
    if ns is not None:
        cmd = ["ip", "netns", "exec", ns] + cmd
    r = subprocess.run(cmd, check=False, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout if capture else r.returncode


TAG_PREFIX = "gbl"


def _unwind(signum, _frame):
    raise SystemExit(128 + signum)


def sweep_orphans():
    """Removes the namespaces of Labs whose process is gone (`gbl<pid>-*`, left by a SIGKILL)."""
    names = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split()
    for ns in names:
        tag = ns.split("-", 1)[0]
        pid = tag[len(TAG_PREFIX):]
        if not (tag.startswith(TAG_PREFIX) and pid.isdigit()) or os.path.exists(f"/proc/{pid}"):
            continue
        for p in subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True).stdout.split():
            subprocess.run(["kill", "-9", p], capture_output=True)
        sh("ip", "netns", "del", ns, check=False)


class Lab:
    """Hosts on one bridge. `Lab(["node", "plant", "sub"])` makes namespaces `<tag>-node`, … with
    addresses 10.77.<subnet>.1, .2, …; `with Lab(...) as lab:` removes them again."""

    def __init__(self, hosts, subnet=None, tag=None, delay=None):
        """`delay`: {host: (one-way delay [s], jitter [s])} for the hosts whose link is delayed."""
        self.tag = tag or f"{TAG_PREFIX}{os.getpid()}"
        self.delay = dict(delay or {})
        self.subnet = subnet if subnet is not None else (os.getpid() % 200) + 20
        self.hosts = list(hosts)
        self.switch = f"{self.tag}-sw"
        self.addr = {h: f"10.77.{self.subnet}.{i + 1}" for i, h in enumerate(self.hosts)}
        self.cut = set()
        self.loss = {}
        self.relays = []

    def ns(self, host):
        return f"{self.tag}-{host}"

    def port(self, host):
        """The host's port on the bridge (where the fault rules act)."""
        i = self.hosts.index(host)
        return f"b{i}" if host in self.delay else f"p{i}"

    def __enter__(self):
        sweep_orphans()
        # SIGTERM (a timeout, a job killed) and SIGHUP unwind like Ctrl-C, so that `with` still
        # removes the namespaces; only SIGKILL leaves them, and the next Lab sweeps those.
        for sig in (signal.SIGTERM, signal.SIGHUP):
            signal.signal(sig, _unwind)
        try:
            self.up()
        except BaseException:
            self.down()
            raise
        return self

    def __exit__(self, *exc):
        self.down()

    def up(self):
        sw = self.switch
        sh("ip", "netns", "add", sw)
        sh("ip", "-n", sw, "link", "set", "lo", "up")
        sh("ip", "-n", sw, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0")
        sh("ip", "-n", sw, "link", "set", "br0", "up")
        for i, h in enumerate(self.hosts):
            ns, port = self.ns(h), f"p{i}"
            sh("ip", "netns", "add", ns)
            sh("ip", "-n", ns, "link", "set", "lo", "up")
            # The pair is made inside the switch's namespace and its far end moved into the host's:
            # neither end ever exists in the machine's own namespace.
            sh("ip", "-n", sw, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns)
            if h in self.delay:
                # host eth0 -- p<i> ~delay line~ d<i> -- b<i> on the bridge
                d, b = f"d{i}", f"b{i}"
                sh("ip", "-n", sw, "link", "add", d, "type", "veth", "peer", "name", b)
                sh("ip", "-n", sw, "link", "set", b, "master", "br0", "up")
                for dev in (port, d):
                    sh("ip", "-n", sw, "link", "set", dev, "promisc", "on", "up")
                delay, jitter = self.delay[h]
                self.relays.append(subprocess.Popen(
                    ["ip", "netns", "exec", sw, sys.executable, os.path.join(HERE, "delay.py"),
                     "--a", port, "--b", d, "--delay", str(delay), "--jitter", str(jitter)],
                    stderr=subprocess.PIPE, text=True))
            else:
                sh("ip", "-n", sw, "link", "set", port, "master", "br0", "up")
            if self.delay:
                # A packet socket (the delay line) sees a frame before veth's checksum offload
                # fills its checksum in, and a TCP segment before it is cut to the MTU: with the
                # offload off, the stack does both, and TCP crosses the delay line too.
                sh("ethtool", "-K", "eth0", "tx", "off", ns=ns)
            sh("ip", "-n", ns, "addr", "add", f"{self.addr[h]}/24", "dev", "eth0")
            sh("ip", "-n", ns, "link", "set", "eth0", "multicast", "on", "up")
            sh("ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")
        # Faults: a set of cut ports, and per-port loss rules (numgen), on the bridge's forward hook.
        rules = (
            "table bridge lab {\n"
            "  set cut { type ifname; }\n"
            "  set mute { type ifname; }\n"
            "  chain faults {\n"
            "    type filter hook forward priority 0; policy accept;\n"
            "    iifname @cut drop\n"
            "    oifname @cut drop\n"
            "    iifname @mute drop\n"
            "  }\n"
            "}\n"
        )
        self.nft_script(rules)

    def relayed(self):
        """What each delay line relayed and dropped, once the lab is down."""
        out = []
        for r in self.relays:
            try:
                out.append(json.loads((r.stderr.read() or "{}").strip().splitlines()[-1]))
            except (ValueError, IndexError):
                out.append({})
        return out

    def down(self):
        for r in self.relays:
            if r.poll() is None:
                r.terminate()
                try:
                    r.wait(5)
                except subprocess.TimeoutExpired:
                    r.kill()
        for ns in [self.ns(h) for h in self.hosts] + [self.switch]:
            pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True).stdout.split()
            for p in pids:
                subprocess.run(["kill", "-9", p], capture_output=True)
            sh("ip", "netns", "del", ns, check=False)

    def nft_script(self, text):
        r = subprocess.run(["ip", "netns", "exec", self.switch, "nft", "-f", "-"], input=text,
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"nft failed: {r.stderr.strip()}\n{text}")

    def partition(self, host):
        """Cuts `host` off the bridge (both directions)."""
        self.nft_script(f"add element bridge lab cut {{ {self.port(host)} }}\n")
        self.cut.add(host)

    def heal(self, host):
        self.nft_script(f"delete element bridge lab cut {{ {self.port(host)} }}\n")
        self.cut.discard(host)

    def mute(self, host):
        """Drops every frame `host` sends (one way: it still hears the others)."""
        self.nft_script(f"add element bridge lab mute {{ {self.port(host)} }}\n")

    def unmute(self, host):
        self.nft_script(f"delete element bridge lab mute {{ {self.port(host)} }}\n")

    def set_loss(self, host, percent):
        """Drops `percent` % of the frames to and from `host` at random (0 removes the rule)."""
        self.nft_script("flush chain bridge lab faults\n"
                        "add rule bridge lab faults iifname @cut drop\n"
                        "add rule bridge lab faults oifname @cut drop\n"
                        "add rule bridge lab faults iifname @mute drop\n")
        if percent:
            self.loss[host] = percent
        else:
            self.loss.pop(host, None)
        for h, pct in self.loss.items():
            p = self.port(h)
            self.nft_script(f"add rule bridge lab faults iifname {p} numgen random mod 100 < {int(round(pct))} drop\n"
                            f"add rule bridge lab faults oifname {p} numgen random mod 100 < {int(round(pct))} drop\n")

    def counters(self):
        return json.loads(sh("nft", "-j", "list", "ruleset", ns=self.switch, capture=True))

    def spawn(self, host, argv, env=None, **kw):
        """Starts `argv` on `host` with stdout piped (lines), stderr to a log file if given."""
        e = dict(os.environ)
        e.update(env or {})
        return subprocess.Popen(["ip", "netns", "exec", self.ns(host)] + list(argv), env=e,
                                stdout=subprocess.PIPE, text=True, bufsize=1, **kw)


class Peer:
    """A peer process on a lab host whose JSON lines (events, `{"ev": …}`) are collected by a
    thread; `stamp`: add the time each was read ("t", CLOCK_MONOTONIC [s]) for peers that do not."""

    def __init__(self, lab, host, argv, env=None, stamp=False, **kw):
        self.events = []
        self.lock = threading.Lock()
        self.stamp = stamp
        self.proc = lab.spawn(host, argv, env=env, **kw)
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            if self.stamp:
                ev["t"] = time.monotonic()
            with self.lock:
                self.events.append(ev)

    def of(self, kind, ns=None):
        """The events of `kind` (of gearbox `ns` only, if given)."""
        with self.lock:
            return [e for e in self.events if e.get("ev") == kind and (ns is None or e.get("ns") == ns)]

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except Exception:
                self.proc.kill()


def msgs_env():
    """PYTHONPATH / LD_LIBRARY_PATH for gearbox_monitor_msgs (tests/interop/build_msgs.sh), in
    front of the caller's own, or None when they are not built."""
    prefix = os.environ.get("GEARBOX_MSGS_PREFIX", os.path.expanduser("~/.cache/gearbox_monitor/msgs"))
    site = glob.glob(os.path.join(prefix, "lib", "python3*", "site-packages"))
    if not site:
        return None
    return {"PYTHONPATH": ":".join(site + [p for p in [os.environ.get("PYTHONPATH")] if p]),
            "LD_LIBRARY_PATH": ":".join([os.path.join(prefix, "lib")] +
                                        [p for p in [os.environ.get("LD_LIBRARY_PATH")] if p])}


def rclpy_env():
    """The environment of an rclpy peer on FastDDS that speaks gearbox_monitor_msgs."""
    return {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp", **(msgs_env() or {})}


def wait_until(pred, timeout, step=0.05):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred():
            return True
        time.sleep(step)
    return pred()


def report(result, node_log, error=None):
    """Prints `result` as JSON (failed with `error`, if given), and on a failure the node log's
    tail (file `node_log`) to stderr; the exit code."""
    if error is not None:
        result["passed"] = False
        result["error"] = error
    print(json.dumps(result, indent=1))
    if not result.get("passed"):
        with open(node_log) as f:
            print("node log (tail):\n" + "".join(f.readlines()[-30:]), file=sys.stderr)
    return 0 if result.get("passed") else 1


def stop_all(node, peers, log):
    """Stops the peers, then the node (SIGTERM, SIGKILL after 10 s), and closes the node's log."""
    for p in peers:
        p.stop()
    node.terminate()
    try:
        node.wait(10)
    except Exception:
        node.kill()
    log.close()
