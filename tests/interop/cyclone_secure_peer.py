#!/usr/bin/env python3
"""A Cyclone DDS 0.10.2 peer of gearbox_monitor with DDS Security, for tests/it/node/security.rs.

    cyclone_secure_peer.py --speed W [--enclave DIR] [--duration S] [--trace FILE]
                           [--interface IF] [--lease S]

With --enclave (an sros2-layout enclave directory, as `gearbox_monitor keystore enclave` makes
it), Cyclone's own security plugins (Debian's libddsc0debian: libdds_security_{auth,ac,crypto}.so)
authenticate, access-control and encrypt the participant as the enclave's signed documents say;
without it, the participant has no security at all. Either way it publishes std_msgs/Float64 on
rt/shaft_speed (W rad/s, 20 Hz) and reads rt/gearbox_monitor/prediction, printing one JSON object
a line, flushed:
    {"ev": "ready"}                                   participant, writer and reader made
    {"ev": "refused", "what": "reader"|"writer", "why": …}  its own access control refused one
    {"ev": "pred", "w": shaft_speed}                  a prediction received
    {"ev": "end", "preds": n, "sent": n}              at the end of --duration
The participant's domain is $ROS_DOMAIN_ID; Cyclone uses lo only unless --interface names another
(tests/net/secure_handshake.py: a lab host's eth0). Run it inside a network namespace whose only
interface is lo (tests/interop/node.sh does), or on a host of tests/net/lab.py.
Needs the `cyclonedds` 0.10.2 Python binding built against Debian's cyclonedds-dev (the PyPI wheels
carry no security plugins): tests/interop/setup.sh makes that venv.
"""
import argparse
import json
import os
import sys
import time

import cyclone_types  # tests/interop/cyclone_types.py

SECURITY_LIB = os.environ.get("GEARBOX_CYCLONE_SECURITY_LIB",
                              "/usr/lib/x86_64-linux-gnu/libddsc0debian")


def emit(**kw):
    sys.stdout.write(json.dumps(kw) + "\n")
    sys.stdout.flush()


def config(enclave, trace, interface="lo", lease=0.0):
    """The Cyclone configuration: one interface (lo), its lease if given [s], and the enclave's six
    files for the three plugins."""
    parts = ["<General><Interfaces><NetworkInterface name=\"%s\" multicast=\"true\"/>"
             "</Interfaces></General>" % interface]
    if lease:
        parts.append("<Discovery><LeaseDuration>%gs</LeaseDuration></Discovery>" % lease)
    if trace:
        parts.append("<Tracing><Verbosity>finest</Verbosity><OutputFile>%s</OutputFile></Tracing>"
                     % trace)
    if enclave:
        f = lambda name: "file:" + os.path.join(os.path.abspath(enclave), name)
        lib = lambda name, fn: ('<Library path="%s/libdds_security_%s.so" initFunction="init_%s" '
                                'finalizeFunction="finalize_%s"/>' % (SECURITY_LIB, name, fn, fn))
        parts.append(
            "<Security>"
            "<Authentication>" + lib("auth", "authentication") +
            "<IdentityCertificate>%s</IdentityCertificate>" % f("cert.pem") +
            "<IdentityCA>%s</IdentityCA>" % f("identity_ca.cert.pem") +
            "<PrivateKey>%s</PrivateKey>" % f("key.pem") +
            "</Authentication>"
            "<AccessControl>" + lib("ac", "access_control") +
            "<PermissionsCA>%s</PermissionsCA>" % f("permissions_ca.cert.pem") +
            "<Governance>%s</Governance>" % f("governance.p7s") +
            "<Permissions>%s</Permissions>" % f("permissions.p7s") +
            "</AccessControl>"
            "<Cryptographic>" + lib("crypto", "crypto") + "</Cryptographic>"
            "</Security>")
    return "<CycloneDDS><Domain Id=\"any\">%s</Domain></CycloneDDS>" % "".join(parts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--speed", type=float, required=True, help="the shaft speed it publishes [rad/s]")
    ap.add_argument("--enclave", help="an sros2 enclave directory; none: no security")
    ap.add_argument("--duration", type=float, default=60.0, help="run time [s]")
    ap.add_argument("--trace", help="Cyclone's trace file (finest), for debugging")
    ap.add_argument("--interface", default="lo", help="the one network interface Cyclone uses")
    ap.add_argument("--lease", type=float, default=0.0, help="participant lease [s]; 0: Cyclone's 10 s")
    args = ap.parse_args()
    # Before the first participant: Cyclone reads its configuration once.
    os.environ["CYCLONEDDS_URI"] = config(args.enclave, args.trace, args.interface, args.lease)

    from cyclonedds.core import DDSException, Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    t = cyclone_types.types()
    Float64, Prediction = t.Float64, t.Prediction

    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    writer = reader = None
    try:
        writer = DataWriter(dp, Topic(dp, "rt/shaft_speed", Float64),
                            qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10)))
    except DDSException as e:
        emit(ev="refused", what="writer", why=str(e))
    try:
        rel = Policy.Reliability.Reliable(duration(seconds=1))
        reader = DataReader(dp, Topic(dp, "rt/gearbox_monitor/prediction", Prediction),
                            qos=Qos(rel, Policy.History.KeepLast(100)))
    except DDSException as e:
        emit(ev="refused", what="reader", why=str(e))
    emit(ev="ready")
    t_end = time.monotonic() + args.duration
    sent = preds = 0
    next_write = time.monotonic()
    while time.monotonic() < t_end:
        if writer is not None and time.monotonic() >= next_write:
            writer.write(Float64(data=args.speed))
            sent += 1
            next_write += 0.05
        if reader is not None:
            for s in reader.take(N=100):
                if isinstance(s, Prediction):
                    preds += 1
                    emit(ev="pred", w=s.shaft_speed)
        time.sleep(0.01)
    emit(ev="end", preds=preds, sent=sent)


if __name__ == "__main__":
    main()
