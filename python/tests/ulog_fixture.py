"""A minimal PX4 ULog writer for the test fixtures, written from the published format
(https://docs.px4.io/main/en/dev_log/ulog_file_format): a 16-byte header (magic, version 1,
start timestamp in microseconds), the definitions (flag bits 'B', an info message 'I', one format
'F' per topic), then for each topic an 'A' (add logged message: multi id, message id, name) and
its 'D' data messages (message id, then the fields packed little-endian in format order), the
data ordered by timestamp. Every message has a 3-byte header: uint16 payload size, uint8 type.
Only what identification reads: fixed-size numeric fields and arrays."""

import struct

_CODES = {"uint64_t": "Q", "int64_t": "q", "uint32_t": "I", "int32_t": "i", "uint16_t": "H", "int16_t": "h",
          "uint8_t": "B", "int8_t": "b", "float": "f", "double": "d", "bool": "?"}


def _message(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _field_code(spec: str) -> str:
    ty, _name = spec.split(" ")
    if "[" in ty:
        base, n = ty[:-1].split("[")
        return _CODES[base] * int(n)
    return _CODES[ty]


def write_ulog(path, start_us: int, topics: dict, sys_name: str = "slung-test") -> None:
    """`topics`: name -> (fields, rows); fields like ["uint64_t timestamp", "float[4] q"] (the
    first must be the timestamp), rows a list of tuples of the flattened field values."""
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", start_us))
    out += _message("B", bytes(8) + bytes(8) + struct.pack("<3Q", 0, 0, 0))
    key = f"char[{len(sys_name)}] sys_name".encode()
    out += _message("I", struct.pack("<B", len(key)) + key + sys_name.encode())
    for name, (fields, _rows) in topics.items():
        assert fields[0] == "uint64_t timestamp"
        out += _message("F", f"{name}:{''.join(f + ';' for f in fields)}".encode())
    stream = []
    for msg_id, (name, (fields, rows)) in enumerate(topics.items()):
        out += _message("A", struct.pack("<BH", 0, msg_id) + name.encode())
        fmt = "<" + "".join(_field_code(f) for f in fields)
        for row in rows:
            stream.append((row[0], msg_id, struct.pack(fmt, *row)))
    stream.sort(key=lambda m: (m[0], m[1]))
    for _t, msg_id, data in stream:
        out += _message("D", struct.pack("<H", msg_id) + data)
    with open(path, "wb") as f:
        f.write(bytes(out))
