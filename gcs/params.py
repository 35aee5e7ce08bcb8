#!/usr/bin/env python3
"""Get or set flowguide guidance parameters (component 191) over MAVLink.

  params.py [--connect URL] [--key-file FILE] get [NAME ...]
  params.py [--connect URL] [--key-file FILE] set NAME VALUE

Exit 0 on success, 2 if a value is refused (the guidance's reason is printed), 1 otherwise.
"""

import argparse
import struct
import sys

import fgcs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    fgcs.add_connect_args(ap)
    sub = ap.add_subparsers(dest="op", required=True)
    g = sub.add_parser("get")
    g.add_argument("names", nargs="*")
    s = sub.add_parser("set")
    s.add_argument("name")
    s.add_argument("value", type=float)
    a = ap.parse_args(argv)
    m = fgcs.connect(a.connect, key_file=a.key_file)
    if a.op == "get":
        values = fgcs.params(m) if not a.names else {n: fgcs.param_get(m, n) for n in a.names}
        for k in sorted(values):
            print(f"{k:<16} {values[k]:g}")
        return 0
    value, refusal = fgcs.param_set(m, a.name, a.value)
    if value != struct.unpack("f", struct.pack("f", a.value))[0]:
        print(f"refused: {refusal or 'value not taken'}; {a.name} stays {value:g}", file=sys.stderr)
        return 2
    print(f"{a.name} = {value:g}")
    return 0


if __name__ == "__main__":
    fgcs.script(main)
