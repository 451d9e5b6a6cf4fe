#!/usr/bin/env python3
"""How long a REST "stop" takes while slow requests hold the server's handler threads (standard library only).

    build/lfd-server --port 18555 --data-dir /tmp/probe-data &
    python3 tests/bench/probe_stop_behind_decodes.py 18555 /tmp/probe-data/token 6

Teaches a skill with the simulated teacher, starts its reproduction, sends K concurrent POST
/speech/recognize of 29 s of real people's speech (the one-second clips of tests/data/speech-commands-dev
one after another), and 1 s later POST /commands {"text": "stop"}; prints one JSON line with the stop's
time, its reply and each decode's time. 2026-12-25, K = 6: 22.5 s ("I am not moving.": the reproduction had
ended) when a stop waited for a handler thread, 0.002 s ("Stopped. Which hand?") on a thread of its own.
"""
import glob, http.client, json, os, struct, sys, threading, time

port, token, k = int(sys.argv[1]), open(sys.argv[2]).read().strip(), int(sys.argv[3])
auth = {'Authorization': 'Bearer ' + token}


def request(method, path, body=None, ctype='application/json'):
    c = http.client.HTTPConnection('127.0.0.1', port, timeout=300)
    t0 = time.time()
    c.request(method, path, body=body, headers=dict(auth, **{'Content-Type': ctype}))
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data, time.time() - t0


def say(text):
    status, data, dt = request('POST', '/api/v1/commands', json.dumps({'text': text}))
    return status, json.loads(data), dt


say('pay attention')
for cell in ([1, 1], [3, 3], [5, 2]):
    request('PUT', '/api/v1/sim/scene', json.dumps({'blue_block': cell}))
    say('start demonstration')
    request('POST', '/api/v1/sim/teacher/demonstrate', '{}')
    say('stop demonstration')
say("that's all")
here = os.path.dirname(os.path.abspath(__file__))
pcm = b''
for f in sorted(glob.glob(os.path.join(here, '..', 'data', 'speech-commands-dev', '_unknown_', '*.wav')))[:29]:
    d = open(f, 'rb').read()
    i = d.find(b'data')
    pcm += d[i + 8:i + 8 + struct.unpack('<I', d[i + 4:i + 8])[0]]
pcm = pcm[:16000 * 2 * 29]
wav = (b'RIFF' + struct.pack('<I', 36 + len(pcm)) + b'WAVEfmt ' + struct.pack('<IHHIIHH', 16, 1, 1, 16000, 32000, 2, 16) +
       b'data' + struct.pack('<I', len(pcm)) + pcm)
out = {'imitate': say('imitate')[1], 'decode_s': []}
time.sleep(0.5)
threads = [threading.Thread(target=lambda: out['decode_s'].append(request('POST', '/api/v1/speech/recognize', wav, 'audio/wav')[2]))
           for _ in range(k)]
for t in threads:
    t.start()
time.sleep(1.0)
status, reply, dt = say('stop')
out.update({'stop_status': status, 'stop_reply': reply, 'stop_s': dt})
for t in threads:
    t.join()
print(json.dumps(out))
