"""The CAN decoder against cantools' own Python encoder and decoder (an independent
implementation of data/vehicle.dbc).

  python can_oracle.py encode N SEED OUT   frames encoded by cantools from random values:
                                           'ID HEXDATA SPEED STEER COUNTER VALID' lines
  python can_oracle.py decode IN            frames written by the C encoder ('ID HEXDATA SPEED STEER'
                                           lines): decoded by cantools, compared; TAP lines out
"""
import random
import struct
import sys

import cantools

db = cantools.database.load_file("data/vehicle.dbc")
ws = db.get_message_by_name("WHEEL_SPEED")
st = db.get_message_by_name("STEERING")


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


if sys.argv[1] == "encode":
    n, seed, out = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    rnd = random.Random(seed)
    with open(out, "w") as fp:
        for i in range(n):
            v = f32(rnd.uniform(-50, 50))
            s = f32(rnd.uniform(-1.2, 1.2))
            c = rnd.randrange(16)
            ok = rnd.randrange(2)
            a = ws.encode({"SpeedRearLeft": v, "Counter": c, "Valid": ok})
            b = st.encode({"SteeringAngle": s, "Counter": c, "Valid": ok})
            fp.write("%x %s %r %r %d %d\n" % (st.frame_id, b.hex(), v, s, c, ok))
            fp.write("%x %s %r %r %d %d\n" % (ws.frame_id, a.hex(), v, s, c, ok))
elif sys.argv[1] == "decode":
    n = 0
    bad = 0
    for line in open(sys.argv[2]):
        fid, data, v, s = line.split()
        m = db.get_message_by_frame_id(int(fid, 16)).decode(bytes.fromhex(data))
        n += 1
        if int(fid, 16) == ws.frame_id:
            good = m["SpeedRearLeft"] == f32(float(v)) and m["Valid"] == 1
        else:
            good = m["SteeringAngle"] == f32(float(s)) and m["Valid"] == 1
        if not good:
            bad += 1
            print("not ok - cantools decodes %s %s as %r (expected %s %s)" % (fid, data, m, v, s))
    print("%s %d - cantools decodes the %d frames the C encoder wrote (%d wrong)" % ("ok" if bad == 0 else "not ok",
                                                                                    n, n, bad))
