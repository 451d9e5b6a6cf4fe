#!/usr/bin/env python3
"""How long a "stop" typed over the stream takes while other clients start dictation (standard library only).

    build/lfd-server --port 18555 --data-dir /tmp/probe-data &
    python3 tests/bench/probe_stream_stop.py 18555 /tmp/probe-data/token

For 0 and 2 other clients sending {"type": "audio_start"} at once (each starts a recogniser process), one
client sends {"type": "command", "text": "stop"} and waits for its reply; prints one JSON line of the
seconds. 2026-12-25: 0.83 s with 2 starting when the stop waited for the shared stream-command threads;
on the urgent thread 0.005 s (0.002 s with none starting).
"""
import base64, json, os, socket, struct, sys, time

port, token = int(sys.argv[1]), open(sys.argv[2]).read().strip()


def connect():
    s = socket.create_connection(('127.0.0.1', port), timeout=30)
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(('GET /api/v1/stream?token=%s HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n'
               'Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n' % (token, key)).encode())
    head = b''
    while b'\r\n\r\n' not in head:
        head += s.recv(4096)
    return s, head.split(b'\r\n\r\n', 1)[1]


def send_text(s, text):
    data, mask = text.encode(), os.urandom(4)
    n = len(data)
    hdr = struct.pack('!BB', 0x81, 0x80 | n) if n < 126 else struct.pack('!BBH', 0x81, 0x80 | 126, n)
    s.sendall(hdr + mask + bytes(c ^ mask[i % 4] for i, c in enumerate(data)))


def wait_for(s, buf, type_):
    while True:
        i = 0
        while i + 2 <= len(buf):
            n, j = buf[i + 1] & 0x7f, i + 2
            if n == 126:
                n, j = struct.unpack('!H', buf[j:j + 2])[0], j + 2
            elif n == 127:
                n, j = struct.unpack('!Q', buf[j:j + 8])[0], j + 8
            if j + n > len(buf):
                break
            if buf[i] & 0x0f == 1:
                try:
                    if json.loads(buf[j:j + n]).get('type') == type_:
                        return
                except ValueError:
                    pass
            i = j + n
        buf = buf[i:] + s.recv(65536)


out = {}
for others in (0, 2):
    starters = [connect()[0] for _ in range(others)]
    s, rest = connect()
    time.sleep(0.5)
    for o in starters:
        send_text(o, '{"type": "audio_start"}')
    t0 = time.time()
    send_text(s, '{"type": "command", "text": "stop"}')
    wait_for(s, rest, 'reply')
    out['stop_s_with_%d_starting' % others] = time.time() - t0
    for o in starters + [s]:
        o.close()
    time.sleep(3)
print(json.dumps(out))
