"""vbnoise.read and vbnoise.write: every attribute the readers keep, in its type."""
import copy
import errno
import pickle

import numpy as np
import pytest

import vbnoise


def test_ply_round_trip_keeps_types(tmp_path):
    arrays = {
        "positions": np.arange(30.0).reshape(10, 3),
        "normals": np.tile([0.0, 0.0, 1.0], (10, 1)),
        "red": np.arange(10, dtype=np.uint8),
        "intensity": np.arange(10, dtype=np.uint16) * 1000,
        "time": np.linspace(0, 1, 10),
    }
    vbnoise.write(tmp_path / "a.ply", arrays)
    back = vbnoise.read(tmp_path / "a.ply")
    assert list(back) == ["positions", "normals", "red", "intensity", "time"]
    for name, values in arrays.items():
        assert back[name].dtype == values.dtype, name
        assert np.array_equal(back[name], values), name


def test_las_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    arrays = {
        "positions": rng.uniform(0, 100, size=(50, 3)),
        "classification": np.full(50, 2, dtype=np.uint8),
        "gps_time": np.linspace(1e5, 1e5 + 1, 50),
        "sigma": rng.uniform(size=50),
        "normals": np.tile([0.0, 0.6, 0.8], (50, 1)),
    }
    vbnoise.write(tmp_path / "a.las", arrays)
    back = vbnoise.read(tmp_path / "a.las")
    assert np.allclose(back["positions"], arrays["positions"], atol=1e-6)
    for name in ("classification", "gps_time", "sigma"):
        assert np.array_equal(back[name], arrays[name]), name
    # Written as the extra bytes nx, ny, nz, read back as the normals (as from PLY): a float64
    # array's as doubles, exactly, any other as floats.
    assert "nx" not in back
    tilted = rng.normal(size=(50, 3))
    tilted /= np.linalg.norm(tilted, axis=1)[:, None]
    for normals in (tilted, tilted.astype(np.float32)):
        vbnoise.write(tmp_path / "n.las", {**arrays, "normals": normals})
        back = vbnoise.read(tmp_path / "n.las")
        assert back["normals"].dtype == np.float64
        assert np.array_equal(back["normals"], normals)
        vbnoise.write(tmp_path / "n.ply", back)
        assert np.array_equal(vbnoise.read(tmp_path / "n.ply")["normals"], normals)


def test_errors(tmp_path):
    with pytest.raises(vbnoise.IoError, match="no such file"):
        vbnoise.read(tmp_path / "missing.ply")
    with pytest.raises(OSError):
        vbnoise.read(tmp_path / "missing.las")
    # As open() does: the builtin subclass of the errno, which is set; str() is the message.
    with pytest.raises(FileNotFoundError) as missing:
        vbnoise.read(tmp_path / "missing.xyz")
    assert isinstance(missing.value, vbnoise.IoError)
    assert missing.value.errno == errno.ENOENT
    assert str(missing.value) == f"{tmp_path / 'missing.xyz'}: no such file"
    assert missing.value.filename == str(tmp_path / "missing.xyz")
    # A pickle (a process pool's result) or a copy keeps errno, strerror and filename.
    for again in (pickle.loads(pickle.dumps(missing.value)), copy.deepcopy(missing.value)):
        assert type(again) is type(missing.value)
        assert (again.errno, again.strerror, again.filename, str(again)) == (
            missing.value.errno, missing.value.strerror, missing.value.filename,
            str(missing.value))
    (tmp_path / "file.txt").write_text("")
    with pytest.raises(NotADirectoryError):
        vbnoise.read(tmp_path / "file.txt" / "x.xyz")
    # Built by a user as OSError is, it reads as OSError does.
    assert str(vbnoise.IoError(2, "No such file", "f.ply")) == "[Errno 2] No such file: 'f.ply'"
    (tmp_path / "folder.ply").mkdir()
    with pytest.raises(IsADirectoryError):
        vbnoise.read(tmp_path / "folder.ply")
    (tmp_path / "scans").mkdir()  # no extension, as most scan folders
    with pytest.raises(IsADirectoryError):
        vbnoise.read(tmp_path / "scans")
    with pytest.raises(IsADirectoryError):
        vbnoise.write(tmp_path / "folder.ply", {"positions": np.zeros((3, 3))})
    with pytest.raises(FileNotFoundError):
        vbnoise.write(tmp_path / "no" / "such" / "folder.ply", {"positions": np.zeros((3, 3))})
    # A file whose content is at fault has no errno.
    (tmp_path / "bad.xyz").write_text("1 2 three\n")
    with pytest.raises(vbnoise.IoError, match="non-number") as bad:
        vbnoise.read(tmp_path / "bad.xyz")
    assert bad.value.errno is None and type(bad.value) is vbnoise.IoError
    with pytest.raises(ValueError, match="positions"):
        vbnoise.write(tmp_path / "x.ply", {"red": np.zeros(3)})
    with pytest.raises(ValueError, match=r"'red' must be a 1-D array of numbers, one per "
                                         r"point \(3\)"):
        vbnoise.write(tmp_path / "x.ply", {"positions": np.zeros((3, 3)), "red": np.zeros(4)})
    # No points: refused, as every reader refuses such a file (PLY wrote one).
    for extension in ("ply", "las"):
        with pytest.raises(vbnoise.IoError, match="cannot write: no points"):
            vbnoise.write(tmp_path / f"empty.{extension}", {"positions": np.zeros((0, 3))})
        assert not (tmp_path / f"empty.{extension}").exists()
    # A path that is not UTF-8 keeps its message (it was empty).
    with pytest.raises(vbnoise.IoError, match="no such file"):
        vbnoise.read(bytes(tmp_path) + b"/\xfemissing.ply")
    # A field named as read()'s own keys would replace the coordinates: refused.
    (tmp_path / "clash.ply").write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                        "property float y\nproperty float z\n"
                                        "property float positions\nend_header\n"
                                        "1 2 3 4\n5 6 7 8\n")
    with pytest.raises(vbnoise.IoError, match="'positions' has the name of read") as clash:
        vbnoise.read(tmp_path / "clash.ply")
    assert clash.value.filename == str(tmp_path / "clash.ply")  # it was None


def test_urban_las_attributes(shared_file):
    cloud = vbnoise.read(shared_file("points/urban.las"))
    n = len(cloud["positions"])
    assert n == 13511
    for name, dtype in [("intensity", np.uint16), ("classification", np.uint8),
                        ("return_number", np.uint8), ("gps_time", np.float64),
                        ("point_source_id", np.uint16), ("red", np.uint16),
                        ("scan_angle_rank", np.int8)]:
        assert cloud[name].dtype == dtype, name
        assert cloud[name].shape == (n,)


def test_columns_name_a_headerless_text_file(tmp_path):
    # "x y z intensity" with no header: refused by its column count alone, read by the names.
    rows = np.c_[np.arange(30.0).reshape(10, 3), np.arange(10) * 100.0]
    np.savetxt(tmp_path / "i.xyz", rows)
    with pytest.raises(vbnoise.IoError, match="found 4"):
        vbnoise.read(tmp_path / "i.xyz")
    back = vbnoise.read(tmp_path / "i.xyz", columns="x y z intensity")
    assert list(back) == ["positions", "intensity"]
    assert np.array_equal(back["positions"], rows[:, :3])
    assert np.array_equal(back["intensity"], rows[:, 3])
    # The same names as the CLI's --columns, and the same refusal for a format that names its own.
    vbnoise.write(tmp_path / "a.ply", {"positions": rows[:, :3]})
    with pytest.raises(vbnoise.IoError, match="for a text file"):
        vbnoise.read(tmp_path / "a.ply", columns="x y z")


def test_keys_must_be_str_and_names_hold_no_nul(tmp_path):
    points = np.arange(30.0).reshape(10, 3)
    # str() of the key made 1 and "1" one name, of which the LAS writer kept the last.
    with pytest.raises(TypeError, match="keys must be str"):
        vbnoise.write(tmp_path / "k.las", {"positions": points, 1: np.zeros(10), "1": np.ones(10)})
    with pytest.raises(vbnoise.IoError, match="holds a NUL character"):
        vbnoise.write(tmp_path / "n.las", {"positions": points, "a\0b": np.zeros(10)})
    assert not (tmp_path / "k.las").exists() and not (tmp_path / "n.las").exists()
    # PLY makes it a token as it does blanks.
    vbnoise.write(tmp_path / "n.ply", {"positions": points, "a\0b": np.zeros(10)})
    assert list(vbnoise.read(tmp_path / "n.ply")) == ["positions", "a_b"]
    # Strings are refused by their dtype, whatever they hold.
    for strings in (np.array(list("abcdefghij")), np.array(["1"] * 10)):
        with pytest.raises(TypeError, match=r"array 'f' must be of numbers, not of dtype <U1"):
            vbnoise.write(tmp_path / "s.ply", {"positions": points, "f": strings})


def test_a_name_that_is_not_utf8_is_read_and_written_back(tmp_path):
    # A Latin-1 property name, as an old exporter writes it: read() had raised a bare
    # UnicodeDecodeError naming no file, for a file the CLI reads.
    header = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    header += b"property float z\nproperty float h\xf6he\nend_header\n"
    (tmp_path / "latin.ply").write_bytes(header + b"0 0 0 1\n1 0 0 2\n0 1 0 3\n")
    arrays = vbnoise.read(tmp_path / "latin.ply")
    name = b"h\xf6he".decode("utf-8", "surrogateescape")
    assert list(arrays) == ["positions", name]
    assert arrays[name].tolist() == [1.0, 2.0, 3.0]
    vbnoise.write(tmp_path / "back.las", arrays)  # LAS keeps a name's bytes
    assert vbnoise.read(tmp_path / "back.las")[name].tolist() == [1.0, 2.0, 3.0]
    vbnoise.write(tmp_path / "back.ply", arrays)  # PLY makes each a token's
    assert b"property float h_he\n" in (tmp_path / "back.ply").read_bytes()
    # Errors name it with its byte escaped: pybind11 had dropped the message, left empty.
    with pytest.raises(TypeError, match=r"array 'h\\xf6he' must be of numbers"):
        vbnoise.write(tmp_path / "s.ply", {"positions": arrays["positions"], name: np.array(list("abc"))})
