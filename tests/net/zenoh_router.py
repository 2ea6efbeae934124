#!/usr/bin/env python3
"""A Zenoh router (Python zenoh, mode router) from a zenohd configuration, for the Zenoh tests.

    zenoh_router.py [--config config/zenoh/router.json5] [--listen tcp/127.0.0.1:7447] [--users FILE]

Reads the JSON5 file as zenohd would (config/zenoh/router.json5: the central site's router, with
user-password authentication and access control), with two overrides: --listen replaces its
listen endpoints, --users its user-password dictionary. A relative dictionary path in the file is
taken relative to the repository (zenohd would take it relative to its working directory); one
given with --users relative to the working directory. Prints one JSON line
{"ev": "ready", "zid": …, "listen": […]} once listening, then runs until SIGTERM or SIGINT.
Whatever opens sockets runs in a network namespace of its own (`unshare --net`, tests/net/lab.py):
tests/net/zenoh_acl.py starts it so.
"""
import argparse
import json
import os
import signal
import sys
import threading

import zenoh

REPO = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def config(path, listen=None, users=None):
    """The router's zenoh.Config: the file's, with the overrides, and its dictionary path absolute."""
    conf = zenoh.Config.from_file(path)
    mode = json.loads(conf.get_json("mode"))
    if mode != "router":
        raise SystemExit(f"{path}: mode is {mode!r}, not \"router\"")
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    if users:
        conf.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(os.path.abspath(users)))
    else:
        dictionary = json.loads(conf.get_json("transport/auth/usrpwd/dictionary_file"))
        if dictionary and not os.path.isabs(dictionary):
            conf.insert_json5("transport/auth/usrpwd/dictionary_file",
                              json.dumps(os.path.join(REPO, dictionary)))
    # Never discover anything by multicast, whatever the file says.
    conf.insert_json5("scouting/multicast/enabled", "false")
    return conf


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", default=os.path.join(REPO, "config", "zenoh", "router.json5"))
    ap.add_argument("--listen", action="append", default=[],
                    help="an endpoint to listen on instead of the file's (repeatable)")
    ap.add_argument("--users", help="the user-password dictionary (user:password lines)")
    args = ap.parse_args()

    zenoh.init_log_from_env_or("error")
    conf = config(args.config, args.listen, args.users)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    session = zenoh.open(conf)
    sys.stdout.write(json.dumps({"ev": "ready", "zid": str(session.zid()),
                                 "listen": json.loads(conf.get_json("listen/endpoints"))}) + "\n")
    sys.stdout.flush()
    while not stop.wait(0.5):
        pass
    session.close()


if __name__ == "__main__":
    main()
