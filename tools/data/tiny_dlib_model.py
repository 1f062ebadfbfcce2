#!/usr/bin/python3
# tools/data/tiny_dlib_model.py [FIELD=VALUE ...] — writes to stdout a tiny well-formed dlib
# shape_predictor file (dlib's binary serialisation, version 1): 2 parts, 1 cascade of 1
# tree with 1 split. It is the seed of `make fuzz-dlib` (tests/fuzz/seeds/fuzz_dlib_model/
# tiny_model) that the wrapper's reader takes, so the fuzzer explores the inputs it accepts;
# dlib's own deserialize reads it too. FIELD=VALUE (FIELD one of mean, thresh, leaf, delta;
# VALUE a number, nan, inf or -inf) puts VALUE in that field's first value: the variants the
# reader refuses (tiny_nan_leaf, the seed with `leaf=nan`; tests/cli_landmarks.sh).
# dlib's pack_int: a byte with the length (0x80: negative), then the value's bytes, least
# significant first; a float is its mantissa and exponent so (dlib's float_details: the
# exponent 32000 is inf, 32001 -inf, 32002 nan).
import math, sys
def u(v):
    b=[]; 
    while True:
        b.append(v & 0xFF); v >>= 8
        if v == 0: break
    return bytes([len(b)]) + bytes(b)
def s(v):
    neg = v < 0; m = -v if neg else v
    b=[]
    while True:
        b.append(m & 0xFF); m >>= 8
        if m == 0: break
    return bytes([len(b) | (0x80 if neg else 0)]) + bytes(b)
def f(x):  # mantissa * 2^exponent, as dlib's float_details
    if math.isnan(x): return s(0) + s(32002)
    if math.isinf(x): return s(0) + s(32000 if x > 0 else 32001)
    if abs(x) < 1024 and x * 16 == int(x * 16): return s(int(x * 16)) + s(-4)  # the tiny model's own values
    fr, e = math.frexp(x)  # x = fr * 2^e, 0.5 <= |fr| < 1: 24 bits of mantissa, a float's
    return s(int(round(fr * (1 << 24)))) + s(e - 24)
set_ = {}
for a in sys.argv[1:]:
    k, _, v = a.partition('=')
    if k not in ('mean', 'thresh', 'leaf', 'delta') or not v:
        sys.exit('usage: tiny_dlib_model.py [mean|thresh|leaf|delta=VALUE ...]')
    set_[k] = float(v)
def first(field, values):  # the field's values, the first replaced where asked
    values = list(values)
    if field in set_: values[0] = set_[field]
    return values
out = b''
out += s(1)                       # version
nr = 4
out += s(-nr) + s(-1)             # initial_shape: 4 x 1 (newer format: negated)
for x in first('mean', (0.25, 0.25, 0.75, 0.25)): out += f(x)
out += u(1)                       # cascades
out += u(1)                       # trees in cascade 0
out += u(1)                       # splits
out += u(0) + u(1) + f(first('thresh', (0.5,))[0])   # idx1, idx2, thresh
out += u(2)                       # leaves
for j, leaf in enumerate(((0.0625, 0, 0, 0.0625), (-0.0625, 0, 0, -0.0625))):
    out += s(-nr) + s(-1)
    for x in (first('leaf', leaf) if j == 0 else leaf): out += f(x)
out += u(1)                       # anchor_idx: one vector per cascade
out += u(2) + u(0) + u(1)
out += u(1)                       # deltas
out += u(2)
for x in first('delta', (0.0625, 0, -0.0625, 0)): out += f(x)
sys.stdout.buffer.write(out)
