"""A fapstream client in plain pyzmq + msgpack: what any language needs (docs/protocol.md).

Run `fapstream serve` first, then: python examples/foreign_client.py "Dobrý den" [PUB CTL]
"""
import sys
import time

import msgpack
import zmq

PUB, CTL = (sys.argv[2:4] if len(sys.argv) > 3 else ["tcp://127.0.0.1:5570", "tcp://127.0.0.1:5571"])
STREAM = "default"
ctx = zmq.Context()
sub = ctx.socket(zmq.SUB)
sub.setsockopt(zmq.SUBSCRIBE, f"{STREAM}/".encode())      # every channel of one stream
sub.setsockopt(zmq.MAXMSGSIZE, 64 * 1024)                  # data messages are <= 64 KiB
sub.connect(PUB)
time.sleep(0.3)                                            # let the subscription reach the producer

req = ctx.socket(zmq.REQ)
req.connect(CTL)
req.send(msgpack.packb({"op": "say", "v": 1, "text": sys.argv[1] if len(sys.argv) > 1 else "Ahoj",
                        "lang": "cs"}))
reply = msgpack.unpackb(req.recv())                        # {"ok": true, "utt": N, "start_pts_ns": ...}
assert reply["ok"], reply["error"]
print("reply", reply)

while True:
    topic, payload = sub.recv_multipart()
    msg = msgpack.unpackb(payload)                         # a map; "type" says which message
    if msg["type"] == "frame":
        fap = [int.from_bytes(msg["fap"][4 * i:4 * i + 4], "little", signed=True) for i in range(68)]
        driven = [n for n in range(1, 69) if msg["mask"][(n - 1) // 8] >> ((n - 1) % 8) & 1]
        print(topic.decode(), msg["seq"], "jaw (FAP 3) =", fap[2] if 3 in driven else "undriven")
    else:
        print(topic.decode(), msg["type"], {k: v for k, v in msg.items() if k not in ("type", "v", "pcm")})
    if msg["type"] == "end" and msg["utt"] == reply["utt"]:
        break
