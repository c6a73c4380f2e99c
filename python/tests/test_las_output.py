"""`vbnoise estimate urban.las -o OUT.las`, checked with numpy alone against the LAS 1.4 R15
layout: every original record byte kept, sigma found through its Extra Bytes descriptor, equal
to the PLY output's scalar_sigma and, bit for bit, to vbnoise.estimate on the same points."""
import struct

import numpy as np

import vbnoise


def extra_bytes(data):
    """name -> (data_type, offset in the extra bytes) from the LASF_Spec record 4 VLR."""
    header_size, = struct.unpack_from("<H", data, 94)
    vlr_count, = struct.unpack_from("<I", data, 100)
    sizes = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 8, 8: 8, 9: 4, 10: 8}
    at, found = header_size, {}
    for _ in range(vlr_count):
        user, record_id, length = struct.unpack_from("<16sHH", data, at + 2)
        if user.rstrip(b"\0") == b"LASF_Spec" and record_id == 4:
            offset = 0
            for d in range(at + 54, at + 54 + length, 192):
                data_type, options = data[d + 2], data[d + 3]
                name = data[d + 4:d + 36].rstrip(b"\0").decode()
                size = options if data_type == 0 else sizes[data_type]
                found[name] = (data_type, offset, data[d + 160:d + 192].rstrip(b"\0").decode())
                offset += size
        at += 54 + length
    return found


def test_urban_las_round_trip(tmp_path, cli, shared_file):
    source = shared_file("points/urban.las")
    cli("estimate", source, "-o", tmp_path / "out.las", "--quiet")
    cli("estimate", source, "-o", tmp_path / "out.ply", "--quiet")
    original, out = source.read_bytes(), (tmp_path / "out.las").read_bytes()
    assert out[:4] == b"LASF" and out[24:26] == bytes([1, 4])
    assert struct.unpack_from("<H", out, 94) == (375,)
    n, = struct.unpack_from("<Q", out, 247)
    old_offset, old_length = struct.unpack_from("<I", original, 96)[0], struct.unpack_from("<H", original, 105)[0]
    new_offset, new_length = struct.unpack_from("<I", out, 96)[0], struct.unpack_from("<H", out, 105)[0]
    assert out[104] == original[104]  # the input's point format is kept
    old = np.frombuffer(original, np.uint8, n * old_length, old_offset).reshape(n, old_length)
    new = np.frombuffer(out, np.uint8, n * new_length, new_offset).reshape(n, new_length)
    assert np.array_equal(new[:, :old_length], old), "every original field byte-identical"

    described = extra_bytes(out)
    data_type, offset, description = described["sigma"]
    assert data_type == 10 and "units" in description
    start = old_length + offset
    sigma = new[:, start:start + 8].copy().view("<f8").ravel()
    ply_sigma = vbnoise.read(tmp_path / "out.ply")["scalar_sigma"]
    assert np.array_equal(sigma.astype(np.float32), ply_sigma, equal_nan=True)
    assert "lattice" not in described  # the default method, diff, has no lattice (vb adds it)

    points = vbnoise.read(source)["positions"]
    assert np.array_equal(vbnoise.estimate(points).sigma, sigma, equal_nan=True)
