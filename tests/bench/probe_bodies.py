#!/usr/bin/env python3
"""What bodies sent without the access token cost a running lfd-server (standard library only).

    build/lfd-server --port 18555 --data-dir /tmp/probe-data &
    (ulimit -n 20000; python3 tests/bench/probe_bodies.py 18555 3000 $(pgrep -f 'lfd-server --port 18555'))

Opens N connections, sends each a POST /api/v1/commands header announcing 1 MiB without a token, then
the 1 MiB, and prints the server's resident memory (VmRSS) after connecting, after sending and for 6 s
after, as one JSON line. 2026-12-25, 3000 connections: 1.38 GB before the body was refused at its header,
0.14 GB after.
"""
import json, socket, sys, time

port, n, pid = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])


def rss_kb():
    for line in open('/proc/%d/status' % pid):
        if line.startswith('VmRSS'):
            return int(line.split()[1])


out = {'connections': 0, 'rss_kb_before': rss_kb()}
socks = []
for _ in range(n):
    s = socket.create_connection(('127.0.0.1', port), timeout=5)
    s.sendall(b'POST /api/v1/commands HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n'
              b'Content-Length: 1048576\r\n\r\n')
    s.setblocking(False)
    socks.append(s)
out['connections'] = len(socks)
out['rss_kb_connected'] = rss_kb()
body, sent = b'x' * 1048576, 0
for s in socks:
    view = memoryview(body)
    try:
        while len(view):
            try:
                k = s.send(view)
                view, sent = view[k:], sent + k
            except BlockingIOError:
                time.sleep(0.001)
    except OSError:  # the server answered and closed: the rest is not sent
        pass
out['bytes_sent'] = sent
out['rss_kb_sent'] = rss_kb()
out['rss_kb_after'] = []
for _ in range(3):
    time.sleep(2)
    out['rss_kb_after'].append(rss_kb())
print(json.dumps(out))
