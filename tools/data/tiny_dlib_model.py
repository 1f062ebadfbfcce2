#!/usr/bin/python3
# tools/data/tiny_dlib_model.py — writes to stdout a tiny well-formed dlib shape_predictor
# file (dlib's binary serialisation, version 1): 2 parts, 1 cascade of 1 tree with 1 split.
# It is the seed of `make fuzz-dlib` (tests/fuzz/seeds/fuzz_dlib_model/tiny_model) that the
# wrapper's reader takes, so the fuzzer explores the inputs it accepts; dlib's own
# deserialize reads it too. dlib's pack_int: a byte with the length (0x80: negative), then
# the value's bytes, least significant first; a float is its mantissa and exponent so.
import struct, sys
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
def f(x):  # mantissa * 2^exponent, as dlib's float_details (x a multiple of 1/16 here)
    m = int(round(x * 16)); return s(m) + s(-4)
out = b''
out += s(1)                       # version
nr = 4
out += s(-nr) + s(-1)             # initial_shape: 4 x 1 (newer format: negated)
for x in (0.25, 0.25, 0.75, 0.25): out += f(x)
out += u(1)                       # cascades
out += u(1)                       # trees in cascade 0
out += u(1)                       # splits
out += u(0) + u(1) + f(0.5)       # idx1, idx2, thresh
out += u(2)                       # leaves
for leaf in ((0.0625, 0, 0, 0.0625), (-0.0625, 0, 0, -0.0625)):
    out += s(-nr) + s(-1)
    for x in leaf: out += f(x)
out += u(1)                       # anchor_idx: one vector per cascade
out += u(2) + u(0) + u(1)
out += u(1)                       # deltas
out += u(2) + f(0.0625) + f(0) + f(-0.0625) + f(0)
sys.stdout.buffer.write(out)
